// Live orbits (x-y, µm) at AMB 1, the disk and AMB 2, autoscaled to the orbit with equal x and y scales
// (circles stay round), the 250 µm touchdown clearance circle on request (a checkbox), and time traces of x
// and y per plane against rig time in seconds. Telemetry frames only go into fixed-size rings (cheap: they
// can arrive at 1 kHz); drawing happens once per animation frame, and only when something new arrived and
// the panel is on screen, so the frame rate does not depend on the telemetry rate.
//
// Decimation is by whole samples: a sample's x and y (and t) stay together. The dashboard subscribes at
// the daemon's base rate (1 kHz, one sample per frame); were frames to come faster than `sampleHz`, each
// bucket of 1/sampleHz s keeps the one whole sample of largest radius. (Keeping the x peak and the y peak
// of a bucket separately puts points off the orbit: a circle is drawn as a square.)

import { makePlot, PLANES, xyPolyline } from './plots.js';

export const CLEARANCE_UM = 250;
const MIN_SPAN_UM = 4;     // the smallest autoscaled span (a rotor at rest shows its noise, not a dot)
const MARGIN = 1.15;       // autoscale margin around the orbit

/** Per plane: folds samples into buckets of 1/rate_hz s by rig time, keeping the whole sample of largest radius. */
export class WholeSampleDecimator {
  constructor(rateHz) { this.rateHz = rateHz; this.open = false; this.start = 0; this.end = 0; this.t = 0; this.x = 0; this.y = 0; this.r2 = -1; }
  /** Adds (t, x, y); returns the closed bucket's sample [t, x, y] when this sample opened a new bucket, else null. */
  add(t, x, y) {
    let out = null;
    // a bucket closes at its end or when time goes back (a new rig session, a test feed)
    if (this.open && (t >= this.end || t < this.start)) { out = [this.t, this.x, this.y]; this.open = false; }
    // a bucket opens at its first sample; 5 % short of the period, so samples arriving at the rate (with a
    // little jitter) each get their own bucket
    if (!this.open) { this.open = true; this.start = t; this.end = t + 0.95 / this.rateHz; this.r2 = -1; }
    const r2 = x * x + y * y;
    if (r2 > this.r2) { this.r2 = r2; this.t = t; this.x = x; this.y = y; }
    return out;
  }
}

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

/** Equal-span ranges around [lo, hi] per axis (the plots are square: a circle stays round). */
export function squareRanges(xlo, xhi, ylo, yhi, minSpan = MIN_SPAN_UM) {
  const span = Math.max(minSpan, xhi - xlo, yhi - ylo) * MARGIN;
  const xc = (xlo + xhi) / 2, yc = (ylo + yhi) / 2;
  return { x: [xc - span / 2, xc + span / 2], y: [yc - span / 2, yc + span / 2], span };
}

function extents(xs, ys) {
  let xlo = Infinity, xhi = -Infinity, ylo = Infinity, yhi = -Infinity;
  for (let i = 0; i < xs.length; i++) {
    const x = xs[i], y = ys[i];
    if (x < xlo) xlo = x; if (x > xhi) xhi = x;
    if (y < ylo) ylo = y; if (y > yhi) yhi = y;
  }
  return xs.length ? { xlo, xhi, ylo, yhi } : { xlo: -1, xhi: 1, ylo: -1, yhi: 1 };
}

function orbitOpts(p, orbits) {
  const axisFont = '10px system-ui';
  return {
    mode: 2,
    legend: { show: false },
    cursor: { show: false, drag: { x: false, y: false } },
    scales: {
      x: { time: false, auto: false, range: () => orbits.ranges[p.key].x },
      y: { auto: false, range: () => orbits.ranges[p.key].y },
    },
    axes: [
      { scale: 'x', size: 28, space: 40, font: axisFont, ticks: { size: 3 }, label: 'x µm', labelSize: 14, labelFont: axisFont },
      { scale: 'y', size: 36, space: 30, font: axisFont, ticks: { size: 3 }, label: 'y µm', labelSize: 14, labelFont: axisFont },
    ],
    series: [
      {},
      { label: 'clearance', stroke: '#8b949e', width: 1, dash: [5, 4], points: { show: false }, paths: xyPolyline },
      { label: p.short, stroke: p.color, width: 1.25, points: { show: false }, paths: xyPolyline },
    ],
    hooks: { draw: [(u) => latestDot(u, p.color)] },
  };
}

/** The latest position as a dot: a rotor sitting still still shows where it is. */
function latestDot(u, color) {
  const d = u.data[2];
  const k = d[0].length - 1;
  if (k < 0) return;
  const x = u.valToPos(d[0][k], 'x', true), y = u.valToPos(d[1][k], 'y', true);
  const ctx = u.ctx;
  ctx.save();
  ctx.beginPath();
  ctx.arc(x, y, 3.5 * devicePixelRatio, 0, 2 * Math.PI);
  ctx.fillStyle = color;
  ctx.fill();
  ctx.restore();
}

function traceOpts(p) {
  const axisFont = '10px system-ui';
  return {
    legend: { show: true, live: false },
    cursor: { show: false },
    scales: { x: { time: false } },
    axes: [
      { size: 32, space: 50, font: axisFont, ticks: { size: 3 }, label: 'rig time (s)', labelSize: 12, labelFont: axisFont },
      { size: 40, space: 25, font: axisFont, ticks: { size: 3 }, label: 'µm', labelSize: 12, labelFont: axisFont },
    ],
    series: [
      { label: 't (s)' },
      { label: `${p.short} x (µm)`, stroke: p.color, width: 1, points: { show: false } },
      { label: 'y (µm)', stroke: '#8250df', width: 1, points: { show: false } },
    ],
  };
}

export class Orbits {
  constructor({ root, tracesRoot, capacity = 1000, sampleHz = 1000, clearanceBox = null, isVisible = () => true }) {
    this.root = root;
    this.tracesRoot = tracesRoot;
    this.capacity = capacity;
    this.sampleHz = sampleHz;
    this.isVisible = isVisible;
    this.rings = Object.fromEntries(PLANES.map((p) => [p.key, new Ring(capacity)]));
    this.decimators = Object.fromEntries(PLANES.map((p) => [p.key, new WholeSampleDecimator(sampleHz)]));
    this.ranges = Object.fromEntries(PLANES.map((p) => [p.key, squareRanges(-1, 1, -1, 1)]));
    this.showClearance = !!(clearanceBox && clearanceBox.checked);
    if (clearanceBox) clearanceBox.addEventListener('change', () => { this.showClearance = clearanceBox.checked; this.dirty = true; });
    this.dirty = true;
    this.frames = 0;    // animation frames seen
    this.redraws = 0;   // frames that redrew the plots
    this.frames_total_ms = 0;
    this.lastMsg = null;
    this.orbitPlots = {};
    this.tracePlots = {};
    this.clear = circle(CLEARANCE_UM);
    this.none = [[], []];
    this.build();
    this.loop = this.loop.bind(this);
    requestAnimationFrame(this.loop);
  }

  build() {
    for (const p of PLANES) {
      const box = this.root.querySelector(`.orbit[data-plane="${p.key}"] .plot`);
      this.orbitPlots[p.key] = makePlot(box, orbitOpts(p, this), [null, this.none, [[], []]]);
      const tbox = this.tracesRoot.querySelector(`.trace[data-plane="${p.key}"]`);
      this.tracePlots[p.key] = makePlot(tbox, traceOpts(p), [[], [], []]);
    }
  }

  /** One telemetry message ({t_s, planes:{amb1:{x_um,y_um},...}}), from the WebSocket or a test feed. */
  feedTelemetry(msg) {
    const planes = msg && msg.planes;
    if (!planes) return;
    const t = typeof msg.t_s === 'number' ? msg.t_s : performance.now() / 1000;
    for (const p of PLANES) {
      const v = planes[p.key];
      if (!v || !Number.isFinite(v.x_um) || !Number.isFinite(v.y_um)) continue;
      const s = this.decimators[p.key].add(t, v.x_um, v.y_um);
      if (s) this.rings[p.key].push(s[0], s[1], s[2]);
    }
    this.lastMsg = msg;
    this.dirty = true;
  }

  pointCount() {
    return PLANES.reduce((s, p) => s + this.rings[p.key].total, 0);
  }

  stats() {
    const per = Object.fromEntries(PLANES.map((p) => [p.key, { total: this.rings[p.key].total, shown: this.rings[p.key].count,
      range: this.ranges[p.key] }]));
    return { frames: this.frames, redraws: this.redraws, capacity: this.capacity, sampleHz: this.sampleHz,
      clearance: this.showClearance, planes: per, points: this.pointCount() };
  }

  loop() {
    this.frames++;
    if (this.dirty && this.isVisible()) {
      this.dirty = false;
      this.redraw();
    }
    requestAnimationFrame(this.loop);
  }

  /**
   * The plane's axis ranges: equal spans around the orbit (and the clearance circle when shown). They grow
   * at once and shrink only when the orbit needs less than half the span, so the view does not breathe.
   */
  updateRange(key, o) {
    const e = extents(o.x, o.y);
    if (this.showClearance) {
      e.xlo = Math.min(e.xlo, -CLEARANCE_UM); e.xhi = Math.max(e.xhi, CLEARANCE_UM);
      e.ylo = Math.min(e.ylo, -CLEARANCE_UM); e.yhi = Math.max(e.yhi, CLEARANCE_UM);
    }
    const want = squareRanges(e.xlo, e.xhi, e.ylo, e.yhi);
    const cur = this.ranges[key];
    const inside = want.x[0] >= cur.x[0] && want.x[1] <= cur.x[1] && want.y[0] >= cur.y[0] && want.y[1] <= cur.y[1];
    if (inside && want.span > cur.span / 2) return false;
    this.ranges[key] = want;
    return true;
  }

  redraw() {
    const t0 = performance.now();
    for (const p of PLANES) {
      const o = this.rings[p.key].ordered();
      const u = this.orbitPlots[p.key];
      const rescaled = this.updateRange(p.key, o);
      u.setData([null, this.showClearance ? this.clear : this.none, [o.x, o.y]], false);
      if (rescaled) {
        const r = this.ranges[p.key];
        u.batch(() => {
          u.setScale('x', { min: r.x[0], max: r.x[1] });
          u.setScale('y', { min: r.y[0], max: r.y[1] });
        });
      } else u.redraw(false, false);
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
