// FRF: start a campaign (kind "frf"), watch it, and show the open-loop FRF matrix as the paper's Fig. 5
// (rows: outputs AMB 1 x, AMB 1 y, AMB 2 x, AMB 2 y; columns: inputs in the same order) with the measured, the nominal-model
// and, after a "validation" run on it, the validated-model curves overlaid (Fig. 7). Log frequency axis,
// log magnitude; phase in degrees.

import { fmt, el } from './api.js';
import { makePlot, destroyPlot, logSafe, logAxisValues, logRange, CHANNELS } from './plots.js';
import { startRun, watchRun, runResult, listRuns } from './runs.js';

const $ = (id) => document.getElementById(id);
const CH = CHANNELS;  // the loop's order [A x, A y, B x, B y]
const CURVES = [
  // measured wide and pale underneath, the models thin on top: where they agree all three stay visible
  { key: 'measured', label: 'measured', color: 'rgba(29,35,43,0.45)', width: 3 },
  { key: 'nominal', label: 'nominal model', color: '#1f6feb', width: 1.2, dash: [6, 3] },
  { key: 'validated', label: 'validated model', color: '#cf222e', width: 1.2, dash: [2, 2] },
];

/** Curves [{key, f, G_re, G_im}] -> uPlot data per (i, j) on the union of their frequencies. */
function alignCurves(curves) {
  const fs = new Set();
  for (const c of curves) for (const f of c.f) fs.add(f);
  const x = Array.from(fs).sort((a, b) => a - b);
  const idx = new Map(x.map((f, k) => [f, k]));
  return { x, idx };
}

export class FrfPanel {
  constructor({ app }) {
    this.app = app;
    this.frfId = null;
    this.measured = null;   // FRF result
    this.validation = null; // {id, result}
    this.watch = null;
    this.valWatch = null;
    this.plots = [];
    $('frf-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.start(); });
    $('frf-abort').addEventListener('click', () => this.watch && this.watch.abort());
    $('frf-run-select').addEventListener('change', (ev) => this.select(ev.target.value));
    $('validate-start').addEventListener('click', () => this.validate());
    for (const r of document.querySelectorAll('input[name=bode-part]')) r.addEventListener('change', () => this.render());
    app.on('runs-changed', () => this.refreshRuns());
    app.on('role', () => this.updateButtons());
    this.render();
  }

  updateButtons() {
    const op = this.app.isOperator();
    $('frf-abort').disabled = !(op && this.watch);
    $('validate-start').disabled = !(op && this.measured && !this.valWatch);
  }

  async start() {
    const f = $('frf-form');
    const num = (name) => (f[name].value === '' ? undefined : Number(f[name].value));
    const params = {
      frequencies: { start_hz: num('start_hz'), stop_hz: num('stop_hz'), count: num('count'), spacing: f.spacing.value },
      method: f.method.value,
    };
    for (const k of ['amplitude_A', 'record_samples', 'discard_samples', 'pause_samples']) if (num(k) !== undefined) params[k] = num(k);
    params.include_nominal_model = f.include_nominal_model.checked;
    let id;
    try { id = await startRun({ kind: 'frf', params }, $('frf-progress')); } catch { return; }
    if (this.watch) this.watch.stop();
    this.watch = watchRun(this.app, id, {
      progressBox: $('frf-progress'),
      onDone: async (run) => {
        this.watch = null;
        this.updateButtons();
        await this.refreshRuns();
        if (run.state === 'completed') { $('frf-run-select').value = id; await this.select(id); }
      },
    });
    this.updateButtons();
  }

  async refreshRuns() {
    let frfs = [], vals = [];
    try { [frfs, vals] = await Promise.all([listRuns('frf'), listRuns('validation')]); } catch { return; }
    this.validations = vals;
    const sel = $('frf-run-select');
    const keep = sel.value;
    sel.replaceChildren(el('option', { value: '', text: '(none)' }),
      ...frfs.filter((r) => r.state === 'completed').map((r) => el('option', { value: String(r.id), text: `#${r.id} · ${r.params && r.params.frequencies ? `${r.params.frequencies.count} pts` : ''}` })));
    sel.value = keep;
  }

  async select(id) {
    this.frfId = id ? String(id) : null;
    this.measured = null;
    this.validation = null;
    $('val-summary').replaceChildren();
    if (this.frfId) {
      try { this.measured = await runResult(this.frfId); } catch { /* status bar */ }
      // the latest completed validation of this FRF, if any
      const ofThis = (r) => String(r.frf_run_id ?? (r.provenance && r.provenance.frf_run && r.provenance.frf_run.id) ?? (r.params && r.params.frf_run_id)) === this.frfId;
      const v = (this.validations || []).filter((r) => r.state === 'completed' && ofThis(r)).sort((a, b) => Number(a.id) - Number(b.id)).pop();
      if (v) await this.loadValidation(String(v.id));
    }
    this.updateButtons();
    this.render();
  }

  async validate() {
    if (!this.frfId) return;
    let id;
    // top-level frf_run_id (schema/api_run_start.schema.json): the daemon puts that run's result in params.measured
    try { id = await startRun({ kind: 'validation', params: {}, frf_run_id: Number(this.frfId) }, $('val-progress')); } catch { return; }
    const frfId = this.frfId;
    this.valWatch = watchRun(this.app, id, {
      progressBox: $('val-progress'),
      onDone: async (run) => {
        this.valWatch = null;
        if (run.state === 'completed' && this.frfId === frfId) { await this.loadValidation(id); this.render(); }
        this.updateButtons();
      },
    });
    this.updateButtons();
  }

  async loadValidation(id) {
    try {
      const result = await runResult(id);
      this.validation = { id, result };
    } catch { return; }
    const r = this.validation.result;
    const box = $('val-summary');
    const err = (e) => (e ? `${fmt(e.db, 3)} dB / ${fmt(e.deg, 3)}°` : '-');
    box.replaceChildren(
      el('p', { text: `validation run #${id}: error before ${err(r.error_before)}, after ${err(r.error_after)}` }),
      el('table', { class: 'compact' },
        el('thead', {}, el('tr', {}, el('th', { text: 'parameter' }), el('th', { text: 'nominal' }), el('th', { text: 'fitted' }), el('th', { text: '95 % CI' }))),
        el('tbody', {}, ...(r.parameters || []).map((p) => el('tr', {}, el('td', { text: p.name }), el('td', { class: 'num', text: fmt(p.nominal, 4) }),
          el('td', { class: 'num', text: fmt(p.fitted, 4) }), el('td', { class: 'num', text: Array.isArray(p.ci95) ? p.ci95.map((c) => fmt(c, 3)).join(' … ') : fmt(p.ci95, 3) }))))));
  }

  curves() {
    const out = [];
    const m = this.measured;
    if (m && m.frequencies_hz && m.G_re) {
      out.push({ key: 'measured', f: m.frequencies_hz, G_re: m.G_re, G_im: m.G_im });
      const nom = m.model && m.model.nominal;
      if (nom && nom.G_re) out.push({ key: 'nominal', f: nom.frequencies_hz || m.frequencies_hz, G_re: nom.G_re, G_im: nom.G_im });
    }
    const v = this.validation && this.validation.result;
    if (v && v.validated && v.validated.G_re) {
      const f = v.frequencies_hz || (m && m.frequencies_hz) || [];
      if (!out.some((c) => c.key === 'nominal') && v.nominal && v.nominal.G_re) out.push({ key: 'nominal', f, G_re: v.nominal.G_re, G_im: v.nominal.G_im });
      out.push({ key: 'validated', f, G_re: v.validated.G_re, G_im: v.validated.G_im });
    }
    return out;
  }

  render() {
    const root = $('bode');
    for (const c of this.plots) destroyPlot(c);
    this.plots = [];
    root.replaceChildren();
    const curves = this.curves();
    root.dataset.curves = curves.map((c) => c.key).join(',');
    root.dataset.frfRunId = this.frfId || '';
    $('bode-legend').textContent = curves.length ? CURVES.filter((c) => curves.some((k) => k.key === c.key)).map((c) => c.label).join(' · ') : '';
    if (!curves.length) {
      root.append(el('div', { class: 'empty', text: 'no FRF selected: run a campaign or pick a completed FRF run' }));
      root.dataset.cells = '0';
      return;
    }
    const part = document.querySelector('input[name=bode-part]:checked').value;
    const { x, idx } = alignCurves(curves);
    root.append(el('div', {}), ...CH.map((c) => el('div', { class: 'hdr', text: `input ${c}` })));
    let cells = 0;
    for (let i = 0; i < 4; i++) {
      root.append(el('div', { class: 'hdr rowhdr', text: `output ${CH[i]}` }));
      for (let j = 0; j < 4; j++) {
        const cell = el('div', { class: 'cell plot', dataset: { row: i, col: j } });
        root.append(cell);
        const ys = curves.map((c) => {
          const y = new Array(x.length).fill(null);
          for (let k = 0; k < c.f.length; k++) {
            const re = c.G_re[k] && c.G_re[k][i] ? c.G_re[k][i][j] : null;
            const im = c.G_im[k] && c.G_im[k][i] ? c.G_im[k][i][j] : null;
            if (typeof re !== 'number' || typeof im !== 'number') continue;
            y[idx.get(c.f[k])] = part === 'mag' ? Math.hypot(re, im) : (Math.atan2(im, re) * 180) / Math.PI;
          }
          return part === 'mag' ? logSafe(y) : y;
        });
        const u = makePlot(cell, {
          legend: { show: false },
          cursor: { drag: { x: true, y: false } },
          scales: {
            x: { time: false, distr: 3, log: 10 },
            y: part === 'mag' ? { distr: 3, log: 10, range: logRange } : { range: [-180, 180] },
          },
          axes: [
            { size: 20, space: 40, font: '9px system-ui', ticks: { size: 2 }, values: logAxisValues },
            part === 'mag'
              ? { size: 38, space: 20, font: '9px system-ui', ticks: { size: 2 }, values: logAxisValues }
              : { size: 38, space: 20, font: '9px system-ui', ticks: { size: 2 }, splits: () => [-180, -90, 0, 90, 180] },
          ],
          series: [{ label: 'Hz' }, ...curves.map((c) => {
            const s = CURVES.find((k) => k.key === c.key);
            return { label: s.label, stroke: s.color, width: s.width, dash: s.dash, spanGaps: true, points: { show: false } };
          })],
        }, [x, ...ys]);
        this.plots.push(cell);
        void u;
        cells++;
      }
    }
    root.dataset.cells = String(cells);
    root.dataset.points = String(x.length);
  }
}
