// Mode shapes along the shaft (issue 16): the lateral amplitude of a mode against the axial position z, with
// the disk, the AMB actuators and the sensors marked, and beneath it the orbit of the shaft at a set of nodes
// (an ellipse per node, red when it whirls forward, blue backward, grey on a line).
//
// Two sources, both the daemon's numbers drawn as they come: a closed-loop critical speed of
// GET /api/v1/models/{id}/campbell (critical_speeds[i].mode_shape, the damped mode of the rotor with its PID
// at the crossing) and the undamped planar modes of GET /api/v1/models/{id}/modes?shapes=true (the x plane;
// a planar mode moves on a line). A shape is {z_m, x: [[re, im]], y: [[re, im]], major, minor, whirl}, scaled
// by the daemon so the largest major semi-axis is 1; node k moves as x(t) = Re(X e^{iwt}), y(t) = Re(Y e^{iwt}).

import { el } from './api.js';
import { makePlot } from './plots.js';

const $ = (id) => document.getElementById(id);
const WHIRL_COLOR = { forward: '#cf222e', backward: '#1f6feb', line: '#57606a' };
const STATION_STYLE = [
  { key: 'disks_m', label: 'disk', color: '#cf222e', dash: [] },
  { key: 'amb_actuators_m', label: 'AMB', color: '#1a7f37', dash: [] },
  { key: 'amb_sensors_m', label: 'sensor', color: '#8250df', dash: [4, 3] },
];

/** The amplitude (major semi-axis) of `shape` at the node nearest z [m]. */
export function amplitudeAt(shape, z) {
  let best = 0;
  shape.z_m.forEach((v, k) => { if (Math.abs(v - z) < Math.abs(shape.z_m[best] - z)) best = k; });
  return shape.major[best];
}

/** Each station (disk, AMB, sensor) with the shape's amplitude there: [{kind, z_m, amplitude}]. */
export function stationAmplitudes(shape, stations) {
  return STATION_STYLE.flatMap((s) => (stations[s.key] || []).map((z) => ({ kind: s.label, z_m: z, amplitude: amplitudeAt(shape, z) })));
}

function drawStations(u, stations) {
  const ctx = u.ctx;
  const px = devicePixelRatio;
  ctx.save();
  ctx.font = `${Math.round(10 * px)}px system-ui`;
  ctx.lineWidth = 1.5 * px;
  for (const s of STATION_STYLE) {
    ctx.strokeStyle = s.color;
    ctx.fillStyle = s.color;
    ctx.setLineDash(s.dash.map((d) => d * px));
    (stations[s.key] || []).forEach((z, i) => {
      const x = u.valToPos(z * 1000, 'x', true);
      ctx.beginPath();
      ctx.moveTo(x, u.bbox.top);
      ctx.lineTo(x, u.bbox.top + u.bbox.height);
      ctx.stroke();
      const name = s.label === 'disk' ? 'disk' : `${s.label} ${i + 1}`;
      ctx.fillText(name, x + 3 * px, u.bbox.top + (s.label === 'sensor' ? 24 : 12) * px);
    });
  }
  ctx.restore();
}

// The orbit of node k over one period, as an ellipse in a box of half-size r px around (cx, cy), with a dot
// where t = 0 (the colour says the direction of whirl).
function drawOrbit(ctx, cx, cy, r, X, Y, color) {
  const at = (t) => [X[0] * Math.cos(t) - X[1] * Math.sin(t), Y[0] * Math.cos(t) - Y[1] * Math.sin(t)];
  ctx.strokeStyle = color;
  ctx.fillStyle = color;
  ctx.beginPath();
  for (let i = 0; i <= 48; i += 1) {
    const [x, y] = at((2 * Math.PI * i) / 48);
    if (i) ctx.lineTo(cx + r * x, cy - r * y); else ctx.moveTo(cx + r * x, cy - r * y);
  }
  ctx.stroke();
  const [x0, y0] = at(0);
  ctx.beginPath();
  ctx.arc(cx + r * x0, cy - r * y0, 2.5 * devicePixelRatio, 0, 2 * Math.PI);
  ctx.fill();
}

/** The orbit strip: every `step`-th node's orbit ellipse at its z, to the plot's x scale. */
function drawOrbitStrip(canvas, u, shape) {
  const px = devicePixelRatio;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  canvas.width = Math.round(w * px);
  canvas.height = Math.round(h * px);
  const ctx = canvas.getContext('2d');
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  ctx.lineWidth = 1.5 * px;
  const n = shape.z_m.length;
  const step = Math.max(1, Math.round(n / 12));
  const r = 0.42 * canvas.height;
  const drawn = [];
  for (let k = 0; k < n; k += step) {
    const cx = u.valToPos(shape.z_m[k] * 1000, 'x', true);
    drawOrbit(ctx, cx, canvas.height / 2, r, shape.x[k], shape.y[k], WHIRL_COLOR[shape.whirl[k]] || '#57606a');
    drawn.push(k);
  }
  canvas.dataset.nodes = drawn.join(',');
}

export class ModeShapeView {
  constructor() {
    this.items = [];
    this.plot = null;
    this.shown = null;
    $('shape-select').addEventListener('change', () => this.show(Number($('shape-select').value)));
  }

  /** The shapes to choose from: [{label, shape, stations}], shown in the select; keeps the chosen one. */
  setItems(items) {
    this.items = items;
    const sel = $('shape-select');
    const keep = this.shown ? this.shown.label : null;
    sel.replaceChildren(...items.map((it, i) => el('option', { value: String(i), text: it.label })));
    const again = items.findIndex((it) => it.label === keep);
    if (items.length) this.show(again >= 0 ? again : 0);
  }

  /** Shows the item whose label is `label` (a critical speed clicked in the table or on the plot). */
  showLabel(label) {
    const i = this.items.findIndex((it) => it.label === label);
    if (i >= 0) this.show(i);
  }

  show(i) {
    const it = this.items[i];
    if (!it) return;
    $('shape-select').value = String(i);
    this.shown = it;
    const s = it.shape;
    const zmm = s.z_m.map((z) => z * 1000);
    this.plot = makePlot($('shape-plot'), {
      legend: { show: true, live: false },
      scales: { x: { time: false }, y: { range: [0, 1.1] } },
      axes: [{ label: 'axial position z (mm)', size: 30, labelSize: 16 },
        { label: 'amplitude (major semi-axis, max 1)', size: 46, labelSize: 16 }],
      series: [{ label: 'z (mm)' },
        { label: 'major semi-axis', stroke: '#1d232b', width: 2, points: { show: false } },
        { label: 'minor semi-axis', stroke: '#8c959f', width: 1.5, dash: [5, 3], points: { show: false } }],
      hooks: { draw: [(u) => { drawStations(u, it.stations); drawOrbitStrip($('shape-orbits'), u, s); }] },
    }, [zmm, s.major, s.minor]);
    const st = stationAmplitudes(s, it.stations);
    $('shape-plot').dataset.title = it.label;
    $('shape-plot').dataset.stations = JSON.stringify(st);
    $('shape-stations').replaceChildren(...st.map((x) => el('span', { text: `${x.kind} z ${(x.z_m * 1000).toFixed(0)} mm: ${x.amplitude.toFixed(3)}` })));
  }
}
