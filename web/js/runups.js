// Run-ups: the form (POST /api/v1/runs kind "runup"), live progress and the amplitude-versus-speed plot per
// plane on a log axis (paper Figs. 13-15), and the comparison table in the form of the paper's Table 3
// (low speed, 1st and 2nd resonance per plane) over the runs the user ticks, with ratios to a baseline run.

import { fmt, fmtTime, el } from './api.js';
import { makePlot, PLANES, logSafe, logAxisValues, logRange } from './plots.js';
import { startRun, watchRun, runResult, listRuns, TERMINAL } from './runs.js';
import { RunupViews, runRows } from './runup_views.js';
import { CascadeView } from './cascade.js';

const $ = (id) => document.getElementById(id);

export class RunupPanel {
  constructor({ app }) {
    this.app = app;
    this.watch = null;
    this.live = null;          // {speeds, planes:{amb1:{amp_um:[], radius_um:[]}}}
    this.focus = null;         // {id, result} currently plotted
    this.selected = new Set(); // run ids in the table
    this.baseline = null;
    this.runs = [];
    this.plot = null;
    this.rafPending = false;

    $('runup-form').addEventListener('submit', (ev) => { ev.preventDefault(); this.start(); });
    $('runup-abort').addEventListener('click', () => this.watch && this.watch.abort());
    $('runup-quantity').addEventListener('change', () => this.draw());
    app.on('runs-changed', () => this.refreshRuns());
    app.on('role', () => this.updateButtons());
    $('runup-baseline').addEventListener('change', (ev) => this.chooseBaseline(ev.target.value || null));
    this.makePlot();
    this.views = new RunupViews();
    this.cascade = new CascadeView();
  }

  updateButtons() {
    $('runup-abort').disabled = !(this.watch && this.app.isOperator());
  }

  makePlot() {
    this.plot = makePlot($('runup-plot'), {
      legend: { show: true },
      cursor: { drag: { x: true, y: false } },
      scales: { x: { time: false }, y: { distr: 3, log: 10, range: logRange } },
      axes: [
        { label: 'speed (rpm)', size: 30, labelSize: 16 },
        { label: 'amplitude (µm)', size: 50, labelSize: 16, values: logAxisValues },
      ],
      series: [{ label: 'rpm' }, ...PLANES.map((p) => ({ label: p.label, stroke: p.color, width: 1.5, spanGaps: true, points: { show: false } }))],
    }, [[], [], [], []]);
  }

  quantity() { return $('runup-quantity').value; }

  async start() {
    const f = $('runup-form');
    const live = f.live && f.live.checked;
    const params = {
      max_rpm: Number(f.max_rpm.value),
      accel_rpm_s: Number(f.accel_rpm_s.value),
    };
    // A live run-up uses the rig's own controller and unbalance (docs/API.md).
    if (live) params.live = true;
    else params.unbalance_kg_m = Number(f.unbalance_kg_m.value);
    // the controller goes as the run's top-level controller_id (schema/api_run_start.schema.json); the
    // daemon inlines its file as params.controller
    const body = { kind: 'runup', params };
    if (!live && f.controller_id.value) body.controller_id = Number(f.controller_id.value);
    let id;
    try { id = await startRun(body, $('runup-progress')); } catch { return; }
    this.beginWatch(id, params);
  }

  beginWatch(id, params = {}) {
    if (this.watch) this.watch.stop();
    this.live = { id, speeds: [], planes: Object.fromEntries(PLANES.map((p) => [p.key, { amp_um: [], radius_um: [] }])) };
    this.focus = null;
    this.liveRows = [];
    this.views.setRun({ id: String(id), rows: this.liveRows, live: true });
    $('runup-plot-title').textContent = `run #${id} (live)`;
    $('runup-plot').dataset.runId = id;
    this.draw();
    this.watch = watchRun(this.app, id, {
      progressBox: $('runup-progress'),
      onPoint: (row) => this.addPoint(row),
      onDone: async (run) => {
        this.watch = null;
        this.updateButtons();
        if (run.state === 'completed') {
          this.selected.add(String(id));
          if (!this.baseline) this.baseline = String(id);
          await this.showRun(String(id));
        }
        await this.refreshRuns();
      },
    });
    this.updateButtons();
  }

  addPoint(row) {
    if (!row || !this.live || typeof row.speed_rpm !== 'number') return;
    this.live.speeds.push(row.speed_rpm);
    this.liveRows.push(row);
    this.views.rowAdded();
    for (const p of PLANES) {
      const v = (row.planes && row.planes[p.key]) || {};
      this.live.planes[p.key].amp_um.push(v.amp_um ?? null);
      this.live.planes[p.key].radius_um.push(v.radius_um ?? null);
    }
    if (!this.rafPending) {
      this.rafPending = true;
      requestAnimationFrame(() => { this.rafPending = false; this.draw(); });
    }
  }

  async showRun(id) {
    try {
      const [result, rows] = await Promise.all([runResult(id), runRows(id)]);
      this.focus = { id, result };
      this.views.setRun({ id, rows, result });
      this.cascade.load(id, result);
      if (this.baseline && !this.views.baseline) await this.chooseBaseline(this.baseline);
      this.live = null;
      $('runup-plot-title').textContent = `run #${id}`;
      $('runup-plot').dataset.runId = id;
      this.draw();
      this.renderTable();
    } catch { /* on the status bar */ }
  }

  draw() {
    const q = this.quantity();
    let speeds = [], series = PLANES.map(() => []);
    if (this.live) {
      speeds = this.live.speeds;
      series = PLANES.map((p) => this.live.planes[p.key][q]);
    } else if (this.focus && this.focus.result) {
      const r = this.focus.result;
      speeds = r.speeds_rpm || [];
      series = PLANES.map((p) => (r.planes && r.planes[p.key] && r.planes[p.key][q]) || []);
    }
    // uPlot wants ascending x; a run-up's speeds are, but guard against a repeated last block
    this.plot.setData([Array.from(speeds), ...series.map(logSafe)]);
    $('runup-plot').dataset.points = String(speeds.length);
  }

  async refreshRuns() {
    try {
      this.runs = await listRuns('runup');
    } catch { return; }
    const tbody = $('runup-runs').querySelector('tbody');
    const ctlName = (r) => {
      const c = r.params && r.params.controller;
      const pc = r.provenance && r.provenance.controller;
      const id = (pc && pc.id) ?? r.controller_id;
      if (c && c.name) return id !== undefined && id !== null ? `${c.name} (#${id})` : c.name;
      return id !== undefined && id !== null ? `controller #${id}` : 'default (paper-rig PID)';
    };
    tbody.replaceChildren(...this.runs.map((r) => {
      const id = String(r.id);
      const done = r.state === 'completed';
      const tr = el('tr', { dataset: { runId: id }, class: this.focus && this.focus.id === id ? 'selected' : null },
        el('td', {}, el('input', { type: 'checkbox', 'aria-label': `show run ${id}`, checked: this.selected.has(id), disabled: !done,
          onchange: (ev) => { if (ev.target.checked) this.selected.add(id); else this.selected.delete(id); this.renderTable(); } })),
        el('td', {}, el('input', { type: 'radio', name: 'runup-baseline', 'aria-label': `baseline run ${id}`, checked: this.baseline === id, disabled: !done,
          onchange: () => this.chooseBaseline(id) })),
        el('td', { text: `#${id}` }),
        el('td', {}, el('span', { class: 'state', dataset: { state: r.state }, text: r.state })),
        el('td', { text: ctlName(r) }),
        el('td', { text: fmt(r.params && r.params.max_rpm, 5) }),
        el('td', { text: fmtTime(r.created_at) }));
      tr.addEventListener('click', (ev) => {
        if (ev.target.tagName === 'INPUT') return;
        if (done) this.showRun(id).then(() => this.refreshRuns());
        else if (!TERMINAL.has(r.state) && (!this.watch || this.watch.id !== id)) this.beginWatch(id);
      });
      return tr;
    }));
    this.ctlNames = Object.fromEntries(this.runs.map((r) => [String(r.id), ctlName(r)]));
    this.fillBaselineSelect();
    await this.renderTable();
  }

  /** The baseline for Table 3's ratios and the Bode and polar overlays (null: none). */
  async chooseBaseline(id) {
    this.baseline = id ? String(id) : null;
    if (this.baseline) this.selected.add(this.baseline);
    let base = null;
    if (this.baseline) {
      try {
        const [result, rows] = await Promise.all([runResult(this.baseline), runRows(this.baseline)]);
        base = { id: this.baseline, rows, result };
      } catch { /* on the status bar */ }
    }
    this.views.setBaseline(base);
    await this.refreshRuns();
  }

  fillBaselineSelect() {
    const sel = $('runup-baseline');
    const done = this.runs.filter((r) => r.state === 'completed');
    sel.replaceChildren(el('option', { value: '', text: '(no baseline)' }),
      ...done.map((r) => el('option', { value: String(r.id), text: `#${r.id} ${(this.ctlNames && this.ctlNames[String(r.id)]) || ''}` })));
    sel.value = this.baseline && done.some((r) => String(r.id) === this.baseline) ? this.baseline : '';
  }

  async renderTable() {
    const ids = this.runs.map((r) => String(r.id)).filter((id) => this.selected.has(id));
    const table = $('table3');
    const results = [];
    for (const id of ids) {
      try { results.push({ id, result: await runResult(id) }); } catch { /* on the status bar */ }
    }
    const thead = table.querySelector('thead');
    const tbody = table.querySelector('tbody');
    if (!results.length) {
      thead.replaceChildren();
      tbody.replaceChildren(el('tr', {}, el('td', { class: 'muted', text: 'tick completed run-ups above to compare them' })));
      table.dataset.rows = '0';
      return;
    }
    // docs/API.md puts low_speed_rpm in table3; ambd 0.1.0 has it at the top of the result
    const lowRpm = results.map((r) => (r.result.table3 && r.result.table3.low_speed_rpm) ?? r.result.low_speed_rpm).find((v) => v !== undefined && v !== null);
    thead.replaceChildren(
      el('tr', {}, el('th', { rowspan: 2, text: 'Run' }), el('th', { rowspan: 2, text: 'Controller' }),
        ...PLANES.map((p) => el('th', { colspan: 3, text: `${p.label}` }))),
      el('tr', {}, ...PLANES.flatMap(() => [el('th', { text: `Low speed${lowRpm !== undefined ? ` (${fmt(lowRpm, 4)} rpm)` : ''}` }),
        el('th', { text: '1st mode' }), el('th', { text: '2nd mode' })])));
    const rowOf = (res, plane) => ((res.table3 && res.table3.rows) || []).find((r) => r.plane === plane) || {};
    const base = results.find((r) => r.id === this.baseline);
    tbody.replaceChildren(...results.map(({ id, result }) => {
      const cells = [];
      for (const p of PLANES) {
        const row = rowOf(result, p.key);
        const brow = base ? rowOf(base.result, p.key) : {};
        for (const [k, rpmKey] of [['low_um', null], ['first_um', 'first_rpm'], ['second_um', 'second_rpm']]) {
          const v = row[k];
          const ratio = base && base.id !== id && typeof v === 'number' && typeof brow[k] === 'number' && brow[k] !== 0 ? v / brow[k] : null;
          const title = typeof v !== 'number' ? 'not found in this run-up (no such resonance peak)'
            : (rpmKey && typeof row[rpmKey] === 'number' ? `at ${fmt(row[rpmKey], 4)} rpm` : null);
          cells.push(el('td', { dataset: { plane: p.key, field: k, missing: typeof v !== 'number' ? 'true' : null }, title },
            typeof v === 'number' ? fmt(v, 3) : 'none',
            rpmKey && typeof row[rpmKey] === 'number' ? el('span', { class: 'ratio', text: `@ ${fmt(row[rpmKey], 4)} rpm` }) : null,
            ratio !== null ? el('span', { class: 'ratio', text: `${(ratio * 100).toFixed(0)} % of #${base.id}` }) : null));
        }
      }
      return el('tr', { class: base && base.id === id ? 'baseline' : null, dataset: { runId: id } },
        el('td', { text: `#${id}${base && base.id === id ? ' (baseline)' : ''}` }),
        el('td', { text: (this.ctlNames && this.ctlNames[id]) || '-' }), ...cells);
    }));
    table.dataset.rows = String(results.length);
  }

  async refreshControllers(controllers) {
    const sel = document.querySelector('#runup-form select[name=controller_id]');
    const keep = sel.value;
    sel.replaceChildren(el('option', { value: '', text: "(rig's active controller)" }),
      ...controllers.map((c) => el('option', { value: String(c.id), text: `#${c.id} ${c.name} (${c.kind})` })));
    sel.value = keep;
  }
}
