// Campbell diagram of the rotor in closed loop with its PID (GET /api/v1/models/{id}/campbell, the output
// of `amb campbell-cl`): whirl branches against speed (forward solid, backward dashed), the 1x line, and
// the critical speeds (where a branch crosses 1x) marked and listed, as the paper's Fig. 9.
// Branches are coloured by damping (ratio zeta or log decrement delta = 2 pi zeta / sqrt(1 - zeta^2)) in
// the bands API 684 reads them by, and each critical speed gets its amplification factor AF = 1 / (2 zeta)
// and, against an operating range the user enters, its separation margin and the margin API 684 asks for.
// A click on a critical speed (its table row, or its mark on the plot) opens its mode shape (mode_shape.js),
// beside the undamped planar modes of the supported rotor (GET /api/v1/models/{id}/modes?shapes=true).

import { api, fmt, el, status } from './api.js';
import { makePlot } from './plots.js';
import { ModeShapeView } from './mode_shape.js';

const $ = (id) => document.getElementById(id);
const PALETTE = ['#1f6feb', '#cf222e', '#1a7f37', '#8250df', '#bf8700', '#0a7ea4', '#d1242f', '#57606a'];
// Damping bands by zeta (AF = 1 / (2 zeta)): AF > 10, 5-10, 2.5-5, < 2.5 (critically damped for API 684).
export const DAMPING_BANDS = [
  { max: 0.05, color: '#cf222e', label: 'AF > 10' },
  { max: 0.1, color: '#bf8700', label: 'AF 5-10' },
  { max: 0.2, color: '#1a7f37', label: 'AF 2.5-5' },
  { max: Infinity, color: '#1f6feb', label: 'AF < 2.5 (critically damped)' },
];
export const logDecrement = (z) => (z < 1 ? (2 * Math.PI * z) / Math.sqrt(1 - z * z) : Infinity);
export const bandOf = (z) => DAMPING_BANDS.findIndex((b) => z < b.max);

// API 684 separation margin of a critical speed nc from the operating range [lo, hi] (rpm) and the margin
// required for its amplification factor af; sm null when nc lies inside the range (0 margin).
export function separationMargin(nc, af, lo, hi) {
  const req = (above) => (af < 2.5 ? 0 : (above ? 10 : 0) + 17 * (1 - 1 / (af - 1.5)));
  if (nc < lo) return { sm: (100 * (lo - nc)) / lo, required: req(false) };
  if (nc > hi) return { sm: (100 * (nc - hi)) / hi, required: req(true) };
  return { sm: 0, required: req(nc > (lo + hi) / 2) };
}

// zeta of branch b at speed rpm, interpolated linearly on the speed grid.
function zetaAt(speeds, b, rpm) {
  const z = b.zeta || [];
  let i = 1;
  while (i < speeds.length - 1 && speeds[i] < rpm) i += 1;
  const t = Math.min(1, Math.max(0, (rpm - speeds[i - 1]) / (speeds[i] - speeds[i - 1] || 1)));
  return z[i - 1] + t * (z[i] - z[i - 1]);
}

/** How a critical speed is named in the mode-shape select. */
export const criticalLabel = (c) => `critical ${fmt(c.speed_rpm, 5)} rpm, branch ${c.branch} ${c.whirl} (closed loop)`;

export class CampbellPanel {
  constructor({ app }) {
    this.app = app;
    this.models = [];
    this.data = null;
    $('campbell-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.load(); });
    // Redraw as the operating range is typed (debounced), not on 'change': that fires on blur, so a click on
    // an export button right after typing would redraw the plot under the click.
    let timer = 0;
    const redraw = () => { clearTimeout(timer); timer = setTimeout(() => { if (this.data) this.draw(); }, 250); };
    $('campbell-form').colour_by.addEventListener('change', redraw);
    for (const n of ['op_min_rpm', 'op_max_rpm']) $('campbell-form')[n].addEventListener('input', redraw);
    $('model-create').addEventListener('click', () => this.createModel());
    this.shapes = new ModeShapeView();
    this.planar = null;
    this.makeEmpty();
  }

  makeEmpty() {
    makePlot($('campbell-plot'), { legend: { show: false }, scales: { x: { time: false } }, series: [{}, {}] }, [[], []]);
  }

  async refreshModels() {
    try {
      const { data } = await api('/api/v1/models?limit=100');
      this.models = (data && data.items) || [];
    } catch { return; }
    const sel = $('model-select');
    const keep = sel.value;
    sel.replaceChildren(...(this.models.length ? this.models.map((m) => el('option', { value: String(m.id), text: `#${m.id} ${m.name}` }))
      : [el('option', { value: '', text: '(no model: create one)' })]));
    if (keep && this.models.some((m) => String(m.id) === keep)) sel.value = keep;
    this.app.emit('models', this.models);
  }

  async createModel() {
    try {
      const { data } = await api('/api/v1/models', { method: 'POST', body: { name: 'paper-rig', preset: 'paper-rig' } });
      status(`model #${data.id} created`, 'ok');
      await this.refreshModels();
      $('model-select').value = String(data.id);
    } catch { /* status bar */ }
  }

  async load() {
    const f = $('campbell-form');
    const id = f.model_id.value;
    if (!id) { status('Campbell: no model selected (create a paper-rig model first)', 'error', { sticky: true }); return; }
    const q = new URLSearchParams({ max_rpm: f.max_rpm.value, points: f.points.value });
    try {
      const { data } = await api(`/api/v1/models/${encodeURIComponent(id)}/campbell?${q}`);
      this.data = data;
      const planar = await api(`/api/v1/models/${encodeURIComponent(id)}/modes?shapes=true&boundary=supported&count=4`);
      this.planar = planar.data && planar.data.undamped_planar_shapes;
      this.draw();
    } catch { /* status bar */ }
  }

  draw() {
    const d = this.data && (this.data.campbell || this.data);
    if (!d || !Array.isArray(d.speeds_rpm)) {
      status('Campbell: the answer has no campbell.speeds_rpm', 'error', { sticky: true });
      return;
    }
    const speeds = d.speeds_rpm;
    const branches = d.branches || [];
    const crit = d.critical_speeds || [];
    const oneX = speeds.map((s) => s / 60);
    // a branch the solver lost is reported as 0 Hz: a gap, not a line to the axis
    const ys = branches.map((b) => (b.freq_hz || []).map((v) => (v > 0 ? v : null)));
    const maxF = Math.max(speeds[speeds.length - 1] / 60, ...crit.map((c) => c.freq_hz));
    // a forward/backward pair splits from one frequency at standstill: same colour for both
    const groups = [];
    const pairColor = (i) => {
      const f0 = (branches[i].freq_hz || [0])[0];
      let g = groups.findIndex((v) => Math.abs(v - f0) <= Math.max(0.5, 0.01 * f0));
      if (g < 0) { groups.push(f0); g = groups.length - 1; }
      return PALETTE[g % PALETTE.length];
    };
    const marks = crit.filter((c) => c.speed_rpm >= speeds[0] && c.speed_rpm <= speeds[speeds.length - 1]);
    const f = $('campbell-form');
    const by = f.colour_by.value;
    const lo = Number(f.op_min_rpm.value), hi = Number(f.op_max_rpm.value);
    const range = f.op_min_rpm.value !== '' && f.op_max_rpm.value !== '' && hi > lo && lo > 0 ? [lo, hi] : null;
    const rows = crit.map((c) => {
      const zeta = zetaAt(speeds, branches[c.branch] || {}, c.speed_rpm);
      const af = 1 / (2 * zeta);
      return { c, zeta, af, margin: range ? separationMargin(c.speed_rpm, af, range[0], range[1]) : null };
    });
    makePlot($('campbell-plot'), {
      legend: { show: true, live: false },
      cursor: { drag: { x: true, y: true } },
      scales: { x: { time: false }, y: { range: [0, Math.ceil((maxF * 1.15) / 10) * 10] } },
      axes: [{ label: 'rotor speed (rpm)', size: 30, labelSize: 16 }, { label: 'natural frequency (Hz)', size: 46, labelSize: 16 }],
      series: [
        { label: 'rpm' },
        // coloured by damping: the series line is drawn faint and the hook below strokes each segment
        ...branches.map((b, i) => ({ label: `${i} ${b.whirl === 'forward' ? 'FW' : 'BW'}`,
          stroke: by === 'pair' ? pairColor(i) : 'rgba(87,96,106,0.15)', width: 1.5,
          dash: b.whirl === 'backward' ? [6, 4] : undefined, spanGaps: false, points: { show: false } })),
        { label: '1x', stroke: '#57606a', width: 1.5, points: { show: false } },
      ],
      hooks: {
        ready: [(u) => u.over.addEventListener('click', (ev) => this.clickPlot(u, ev, marks))],
        draw: [(u) => {
          const ctx = u.ctx;
          ctx.save();
          if (range) {  // the operating range, shaded
            const x0 = u.valToPos(range[0], 'x', true), x1 = u.valToPos(range[1], 'x', true);
            ctx.fillStyle = 'rgba(31,111,235,0.07)';
            ctx.fillRect(x0, u.bbox.top, x1 - x0, u.bbox.height);
          }
          if (by !== 'pair') {
            ctx.lineWidth = 2.5 * devicePixelRatio;
            branches.forEach((b, i) => {
              ctx.setLineDash(b.whirl === 'backward' ? [6 * devicePixelRatio, 4 * devicePixelRatio] : []);
              for (let k = 1; k < speeds.length; k += 1) {
                const y0 = ys[i][k - 1], y1 = ys[i][k];
                if (y0 == null || y1 == null) continue;
                const z = 0.5 * ((b.zeta || [])[k - 1] + (b.zeta || [])[k]);
                ctx.strokeStyle = DAMPING_BANDS[bandOf(z)].color;
                ctx.beginPath();
                ctx.moveTo(u.valToPos(speeds[k - 1], 'x', true), u.valToPos(y0, 'y', true));
                ctx.lineTo(u.valToPos(speeds[k], 'x', true), u.valToPos(y1, 'y', true));
                ctx.stroke();
              }
            });
            ctx.setLineDash([]);
          }
          ctx.font = `${Math.round(10 * devicePixelRatio)}px system-ui`;
          for (const c of marks) {
            const x = u.valToPos(c.speed_rpm, 'x', true);
            const y = u.valToPos(c.freq_hz, 'y', true);
            ctx.beginPath();
            ctx.arc(x, y, 5 * devicePixelRatio, 0, 2 * Math.PI);
            ctx.fillStyle = c.whirl === 'forward' ? '#cf222e' : '#ffffff';
            ctx.strokeStyle = '#cf222e';
            ctx.lineWidth = 1.5 * devicePixelRatio;
            ctx.fill();
            ctx.stroke();
            if (c.speed_rpm > 500) {
              ctx.fillStyle = '#1d232b';
              ctx.fillText(`${Math.round(c.speed_rpm)} rpm`, x + 7 * devicePixelRatio, y + (c.whirl === 'forward' ? -4 : 12) * devicePixelRatio);
            }
          }
          ctx.restore();
        }],
      },
    }, [speeds, ...ys, oneX]);
    $('campbell-plot').dataset.branches = String(branches.length);
    $('campbell-plot').dataset.critical = String(marks.length);
    const tbody = $('critical-speeds').querySelector('tbody');
    tbody.replaceChildren(...rows.map(({ c, zeta, af, margin }) => {
      const ok = !margin || margin.required === 0 || margin.sm >= margin.required;
      return el('tr', { 'data-zeta': String(zeta), 'data-af': String(af), 'data-sm': margin ? String(margin.sm) : '' },
        el('td', { text: c.branch }), el('td', { text: c.whirl }),
        el('td', { class: 'num', text: fmt(c.speed_rpm, 5) }), el('td', { class: 'num', text: fmt(c.freq_hz, 4) }),
        el('td', { class: 'num', text: fmt(zeta, 3) }), el('td', { class: 'num', text: fmt(af, 3) }),
        el('td', { class: 'num', text: margin ? fmt(margin.sm, 3) : '' }),
        el('td', { class: 'num', text: margin ? fmt(margin.required, 3) : '' }),
        el('td', { class: margin ? (ok ? 'pass' : 'fail') : '', text: margin ? (ok ? 'meets' : 'too close') : '' }));
    }));
    const legend = $('campbell-legend');
    legend.replaceChildren(...(by === 'pair' ? [el('span', { text: 'colour: forward/backward pair (dashed: backward whirl)' })]
      : DAMPING_BANDS.map((b, i) => {
        const lo = i === 0 ? 0 : DAMPING_BANDS[i - 1].max;
        const txt = by === 'logdec'
          ? `δ ${fmt(logDecrement(lo), 2)}${b.max === Infinity ? '+' : `-${fmt(logDecrement(b.max), 2)}`} (${b.label})`
          : `ζ ${lo}${b.max === Infinity ? '+' : `-${b.max}`} (${b.label})`;
        const span = el('span', { text: txt });
        span.style.setProperty('--swatch', b.color);
        return span;
      })));
    $('campbell-plot').dataset.colourBy = by;
    this.shapeItems(crit, d.stations);
  }

  // The shapes the mode-shape view offers: each critical speed's closed-loop mode, then the undamped planar
  // modes; a click on a critical speed's row selects its shape.
  shapeItems(crit, stations) {
    const items = crit.filter((c) => c.mode_shape).map((c) => ({ label: criticalLabel(c), shape: c.mode_shape, stations }));
    const p = this.planar;
    if (p && Array.isArray(p.modes)) {
      p.modes.forEach((m, k) => items.push({ label: `undamped planar ${k + 1}: ${fmt(m.freq_hz, 4)} Hz (supported, standstill)`,
        shape: m.mode_shape, stations: p.stations }));
    }
    this.shapes.setItems(items);
    $('critical-speeds').querySelectorAll('tbody tr').forEach((tr, k) => {
      tr.addEventListener('click', () => { this.shapes.showLabel(criticalLabel(crit[k])); this.markRow(k); });
    });
  }

  markRow(k) {
    $('critical-speeds').querySelectorAll('tbody tr').forEach((tr, i) => tr.classList.toggle('selected', i === k));
  }

  // A click on the plot near a critical speed's mark (within 12 px) opens its shape.
  clickPlot(u, ev, marks) {
    const r = u.over.getBoundingClientRect();
    const px = ev.clientX - r.left, py = ev.clientY - r.top;
    let best = -1, dist = 12;
    marks.forEach((c, i) => {
      const dd = Math.hypot(u.valToPos(c.speed_rpm, 'x') - px, u.valToPos(c.freq_hz, 'y') - py);
      if (dd < dist) { dist = dd; best = i; }
    });
    if (best >= 0) this.shapes.showLabel(criticalLabel(marks[best]));
  }
}
