// Live orbits (x-y, µm) at AMB 1, the disk and AMB 2 with the 250 µm touchdown clearance circle, and time
// traces of x and y per plane. Telemetry frames only go into fixed-size rings (cheap: they can arrive at
// 1 kHz); drawing happens once per animation frame, and only when something new arrived and the panel is
// on screen, so the frame rate does not depend on the telemetry rate.

import { makePlot, PLANES, xyPolyline } from './plots.js';

export const CLEARANCE_UM = 250;
const LIMIT_UM = 300;

class Ring {
  constructor(n) {
    this.n = n;
    this.t = new Float64Array(n);
    this.x = new Float64Array(n);
    this.y = new Float64Array(n);
    this.head = 0;   // next write index
    this.count = 0;
    this.total = 0;  // points ever pushed
    // ordered copies handed to uPlot (reused, no allocation per frame)
    this.ot = new Float64Array(n);
    this.ox = new Float64Array(n);
    this.oy = new Float64Array(n);
  }
  push(t, x, y) {
    const i = this.head;
    this.t[i] = t; this.x[i] = x; this.y[i] = y;
    this.head = (i + 1) % this.n;
    if (this.count < this.n) this.count++;
    this.total++;
  }
  ordered() {
    const { n, count, head } = this;
    const start = (head - count + n) % n;
    for (const [src, dst] of [[this.t, this.ot], [this.x, this.ox], [this.y, this.oy]]) {
      if (start + count <= n) dst.set(src.subarray(start, start + count), 0);
      else {
        const first = n - start;
        dst.set(src.subarray(start, n), 0);
        dst.set(src.subarray(0, count - first), first);
      }
    }
    return { t: this.ot.subarray(0, count), x: this.ox.subarray(0, count), y: this.oy.subarray(0, count) };
  }
}

function circle(r, n = 129) {
  const xs = [], ys = [];
  for (let i = 0; i < n; i++) {
    const a = (2 * Math.PI * i) / (n - 1);
    xs.push(r * Math.cos(a));
    ys.push(r * Math.sin(a));
  }
  return [xs, ys];
}

export class Orbits {
  constructor({ root, tracesRoot, capacity = 1000, isVisible = () => true }) {
    this.root = root;
    this.tracesRoot = tracesRoot;
    this.capacity = capacity;
    this.isVisible = isVisible;
    this.rings = Object.fromEntries(PLANES.map((p) => [p.key, new Ring(capacity)]));
    this.dirty = true;
    this.frames = 0;    // animation frames seen
    this.redraws = 0;   // frames that redrew the plots
    this.frames_total_ms = 0;
    this.lastMsg = null;
    this.orbitPlots = {};
    this.tracePlots = {};
    this.clear = circle(CLEARANCE_UM);
    this.build();
    this.loop = this.loop.bind(this);
    requestAnimationFrame(this.loop);
  }

  build() {
    for (const p of PLANES) {
      const box = this.root.querySelector(`.orbit[data-plane="${p.key}"] .plot`);
      this.orbitPlots[p.key] = makePlot(box, {
        mode: 2,
        legend: { show: false },
        cursor: { show: false, drag: { x: false, y: false } },
        scales: {
          x: { time: false, auto: false, range: [-LIMIT_UM, LIMIT_UM] },
          y: { auto: false, range: [-LIMIT_UM, LIMIT_UM] },
        },
        axes: [
          { scale: 'x', size: 28, space: 40, font: '10px system-ui', ticks: { size: 3 }, label: 'x µm', labelSize: 14, labelFont: '10px system-ui' },
          { scale: 'y', size: 36, space: 30, font: '10px system-ui', ticks: { size: 3 }, label: 'y µm', labelSize: 14, labelFont: '10px system-ui' },
        ],
        series: [
          {},
          { label: 'clearance', stroke: '#8b949e', width: 1, dash: [5, 4], points: { show: false }, paths: xyPolyline },
          { label: p.short, stroke: p.color, width: 1.25, points: { show: false }, paths: xyPolyline },
        ],
        hooks: {
          // the latest position as a dot: a rotor sitting still still shows where it is
          draw: [(u) => {
            const d = u.data[2];
            const k = d[0].length - 1;
            if (k < 0) return;
            const x = u.valToPos(d[0][k], 'x', true), y = u.valToPos(d[1][k], 'y', true);
            const ctx = u.ctx;
            ctx.save();
            ctx.beginPath();
            ctx.arc(x, y, 3.5 * devicePixelRatio, 0, 2 * Math.PI);
            ctx.fillStyle = p.color;
            ctx.fill();
            ctx.restore();
          }],
        },
      }, [null, this.clear, [[], []]]);

      const tbox = this.tracesRoot.querySelector(`.trace[data-plane="${p.key}"]`);
      this.tracePlots[p.key] = makePlot(tbox, {
        legend: { show: true, live: false },
        cursor: { show: false },
        scales: { x: { time: false } },
        axes: [
          { size: 22, space: 50, font: '10px system-ui', ticks: { size: 3 } },
          { size: 36, space: 25, font: '10px system-ui', ticks: { size: 3 } },
        ],
        series: [
          { label: 't s' },
          { label: `${p.short} x µm`, stroke: p.color, width: 1, points: { show: false } },
          { label: 'y µm', stroke: '#8250df', width: 1, points: { show: false } },
        ],
      }, [[], [], []]);
    }
  }

  /** One telemetry message ({t_s, planes:{amb1:{x_um,y_um},...}}), from the WebSocket or a test feed. */
  feedTelemetry(msg) {
    const planes = msg && msg.planes;
    if (!planes) return;
    const t = typeof msg.t_s === 'number' ? msg.t_s : performance.now() / 1000;
    for (const p of PLANES) {
      const v = planes[p.key];
      if (v && Number.isFinite(v.x_um) && Number.isFinite(v.y_um)) this.rings[p.key].push(t, v.x_um, v.y_um);
    }
    this.lastMsg = msg;
    this.dirty = true;
  }

  pointCount() {
    return PLANES.reduce((s, p) => s + this.rings[p.key].total, 0);
  }

  stats() {
    const per = Object.fromEntries(PLANES.map((p) => [p.key, { total: this.rings[p.key].total, shown: this.rings[p.key].count }]));
    return { frames: this.frames, redraws: this.redraws, capacity: this.capacity, planes: per, points: this.pointCount() };
  }

  loop() {
    this.frames++;
    if (this.dirty && this.isVisible()) {
      this.dirty = false;
      this.redraw();
    }
    requestAnimationFrame(this.loop);
  }

  redraw() {
    const t0 = performance.now();
    for (const p of PLANES) {
      const o = this.rings[p.key].ordered();
      this.orbitPlots[p.key].setData([null, this.clear, [o.x, o.y]], false);
      this.orbitPlots[p.key].redraw(false, false);
      this.tracePlots[p.key].setData([o.t, o.x, o.y]);
    }
    this.redraws++;
    this.frames_total_ms += performance.now() - t0;
    this.root.dataset.points = String(this.pointCount());
    const last = this.rings.amb1;
    if (last.count) {
      const i = (last.head - 1 + last.n) % last.n;
      this.root.dataset.lastX = String(last.x[i]);
      this.root.dataset.lastT = String(last.t[i]);
    }
  }
}
