// Campbell diagram of the rotor in closed loop with its PID (GET /api/v1/models/{id}/campbell, the output
// of `amb campbell-cl`): whirl branches against speed (forward solid, backward dashed), the 1x line, and
// the critical speeds (where a branch crosses 1x) marked and listed, as the paper's Fig. 9.

import { api, fmt, el, status } from './api.js';
import { makePlot } from './plots.js';

const $ = (id) => document.getElementById(id);
const PALETTE = ['#1f6feb', '#cf222e', '#1a7f37', '#8250df', '#bf8700', '#0a7ea4', '#d1242f', '#57606a'];

export class CampbellPanel {
  constructor({ app }) {
    this.app = app;
    this.models = [];
    this.data = null;
    $('campbell-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.load(); });
    $('model-create').addEventListener('click', () => this.createModel());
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
    makePlot($('campbell-plot'), {
      legend: { show: true, live: false },
      cursor: { drag: { x: true, y: true } },
      scales: { x: { time: false }, y: { range: [0, Math.ceil((maxF * 1.15) / 10) * 10] } },
      axes: [{ label: 'rotor speed (rpm)', size: 30, labelSize: 16 }, { label: 'natural frequency (Hz)', size: 46, labelSize: 16 }],
      series: [
        { label: 'rpm' },
        ...branches.map((b, i) => ({ label: `${i} ${b.whirl === 'forward' ? 'FW' : 'BW'}`, stroke: pairColor(i), width: 1.5,
          dash: b.whirl === 'backward' ? [6, 4] : undefined, spanGaps: false, points: { show: false } })),
        { label: '1x', stroke: '#57606a', width: 1.5, points: { show: false } },
      ],
      hooks: {
        draw: [(u) => {
          const ctx = u.ctx;
          ctx.save();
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
    tbody.replaceChildren(...crit.map((c) => el('tr', {}, el('td', { text: c.branch }), el('td', { text: c.whirl }),
      el('td', { class: 'num', text: fmt(c.speed_rpm, 5) }), el('td', { class: 'num', text: fmt(c.freq_hz, 4) }))));
  }
}
