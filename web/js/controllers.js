// Controllers: design (POST /api/v1/runs kind "design-lqg" | "design-pid", the request of
// schema/design_request.schema.json with the paper's Table 2 weights as defaults), the stored controllers,
// a controller's checks (closed-loop poles, margins, ISO 14839-3 zone) and Hankel singular values, and
// activation on the rig after a confirmation. A refusal (409 problem+json with reason and poles) is shown
// in full next to the button as well as on the status bar.

import { api, fmt, fmtTime, el, status, ApiError } from './api.js';
import { makePlot, logSafe, logAxisValues, logRange } from './plots.js';
import { startRun, watchRun } from './runs.js';

const $ = (id) => document.getElementById(id);
const LQG_FIELDS = ['q_first', 'q_second', 'q_rest', 'r', 'qe_scale', 're', 'gn_scale', 'plant_order', 'reduced_order'];
const PID_FIELDS = ['kp', 'ki', 'kd', 'derivative_cutoff_hz', 'output_limit'];

export function confirmDialog(text) {
  const dlg = $('confirm-dialog');
  $('confirm-text').textContent = text;
  return new Promise((resolve) => {
    dlg.addEventListener('close', () => resolve(dlg.returnValue === 'ok'), { once: true });
    dlg.returnValue = '';
    dlg.showModal();
  });
}

export class ControllersPanel {
  constructor({ app }) {
    this.app = app;
    this.controllers = [];
    this.current = null;
    this.edited = new Set();
    const form = $('design-form');
    form.addEventListener('submit', (ev) => { ev.preventDefault(); this.design(); });
    form.kind.addEventListener('change', () => this.kindChanged());
    for (const k of LQG_FIELDS) form[k].addEventListener('input', () => this.edited.add(k));
    $('ctl-activate').addEventListener('click', () => this.activate());
    app.on('role', () => this.updateButtons());
    app.on('rig', (s) => { this.activeId = s.active_controller ? String(s.active_controller.id) : null; });
    this.kindChanged();
    this.hsvEmpty();
  }

  kindChanged() {
    const lqg = $('design-form').kind.value === 'design-lqg';
    for (const fs of document.querySelectorAll('#design-form .lqg-only')) fs.disabled = !lqg;
  }

  updateButtons() {
    $('ctl-activate').disabled = !(this.app.isOperator() && this.current);
  }

  request() {
    const f = $('design-form');
    const num = (k) => (f[k].value === '' ? undefined : Number(f[k].value));
    const pid = {};
    for (const k of PID_FIELDS) if (num(k) !== undefined) pid[k] = num(k);
    const params = { pid: [pid] };
    if (f.kind.value === 'design-lqg') {
      const lqg = {};
      const preset = f.preset.value;
      if (preset) lqg.preset = preset;
      // with a preset, only the fields the user changed override it; custom sends them all
      for (const k of LQG_FIELDS) if ((!preset || this.edited.has(k)) && num(k) !== undefined) lqg[k] = num(k);
      params.lqg = lqg;
    }
    const model = document.getElementById('model-select');
    const body = { kind: f.kind.value, params };
    if (model && model.value) body.model_id = isNaN(Number(model.value)) ? model.value : Number(model.value);
    return body;
  }

  async design() {
    const body = this.request();
    let id;
    try { id = await startRun(body, $('design-progress')); } catch { return; }
    watchRun(this.app, id, {
      progressBox: $('design-progress'),
      onDone: async (run) => {
        await this.refresh();
        if (run.state !== 'completed') return;
        const cid = run.controller_id ?? (run.result && run.result.controller_id);
        if (cid === undefined || cid === null) {
          status(`run #${id} completed without controller_id (docs/API.md: design runs store the controller and put controller_id in the run)`, 'error', { sticky: true });
          return;
        }
        await this.show(String(cid));
      },
    });
  }

  async refresh() {
    try {
      const { data } = await api('/api/v1/controllers?limit=200');
      this.controllers = (data && data.items) || [];
    } catch { return; }
    const tbody = $('controllers-table').querySelector('tbody');
    tbody.replaceChildren(...this.controllers.map((c) => {
      const tr = el('tr', { dataset: { controllerId: String(c.id) }, class: this.current && String(this.current.id) === String(c.id) ? 'selected' : null },
        el('td', { text: `#${c.id}` }), el('td', { text: c.name }), el('td', { text: c.kind }), el('td', { text: fmtTime(c.created_at) }),
        el('td', { text: this.activeId === String(c.id) ? 'active' : '' }));
      tr.addEventListener('click', () => this.show(String(c.id)));
      return tr;
    }));
    this.app.emit('controllers', this.controllers);
  }

  async show(id) {
    let c;
    try { ({ data: c } = await api(`/api/v1/controllers/${encodeURIComponent(id)}`)); } catch { return; }
    this.current = c;
    $('controller-detail').dataset.controllerId = String(c.id);
    $('ctl-title').textContent = `#${c.id} ${c.name} (${c.kind})${c.run_id ? ` from run #${c.run_id}` : ''}`;
    $('ctl-refusal').hidden = true;
    $('ctl-activated').hidden = true;
    for (const tr of document.querySelectorAll('#controllers-table tbody tr')) tr.classList.toggle('selected', tr.dataset.controllerId === String(c.id));
    const file = c.file || {};
    this.renderChecks(file.checks, file.design, file);
    this.renderHsv(file.design);
    this.updateButtons();
  }

  renderChecks(checks, design, file) {
    const box = $('ctl-checks');
    if (!checks) { box.replaceChildren(el('p', { class: 'muted', text: 'this controller file carries no checks' })); return; }
    const stable = checks.stable;
    const zone = checks.iso14839_zone;
    const parts = [
      el('p', {},
        el('span', { class: stable ? 'check-ok' : 'check-bad', text: stable ? 'closed loop stable' : 'closed loop UNSTABLE' }),
        ` · max closed-loop pole |z| = ${fmt(checks.max_pole_modulus, 6)}`,
        ' · ISO 14839-3 zone ', el('span', { class: 'zone', dataset: { zone: zone || '' }, text: zone || '?' })),
    ];
    if (design) {
      parts.push(el('p', { class: 'small muted', text: [design.preset && `preset ${design.preset}`, design.full_order !== undefined && `order ${design.full_order} -> ${design.reduced_order}`,
        design.error_bound !== undefined && `reduction bound ${fmt(design.error_bound, 3)}`, design.hinf_error !== undefined && `H∞ error ${fmt(design.hinf_error, 3)}`,
        file.plant_hash && `plant ${file.plant_hash}`].filter(Boolean).join(' · ') }));
    }
    const unstable = checks.unstable_poles || [];
    if (unstable.length) {
      parts.push(el('h3', { text: `Unstable closed-loop poles (z-plane, ${unstable.length})` }),
        el('p', { class: 'small', text: unstable.slice(0, 12).map((p) => poleText(p)).join(', ') + (unstable.length > 12 ? ' …' : '') }));
    }
    if (Array.isArray(checks.margins)) {
      parts.push(el('h3', { text: 'Margins per channel' }), el('table', { class: 'compact' },
        el('thead', {}, el('tr', {}, ...['channel', 'gain margin', 'lower GM', 'phase margin °', 'delay margin ms'].map((t) => el('th', { text: t })))),
        el('tbody', {}, ...checks.margins.map((m, i) => el('tr', {}, el('td', { text: m.channel ?? i }),
          el('td', { class: 'num', text: fmt(m.gain_margin, 3) }), el('td', { class: 'num', text: fmt(m.gain_margin_lower, 3) }),
          el('td', { class: 'num', text: fmt(m.phase_margin_deg, 3) }), el('td', { class: 'num', text: fmt(m.delay_margin_s * 1000, 3) }))))));
    }
    if (Array.isArray(checks.sensitivity)) {
      parts.push(el('h3', { text: 'Sensitivity peaks (ISO 14839-3)' }), el('table', { class: 'compact' },
        el('thead', {}, el('tr', {}, ...['channel', 'peak', 'at Hz', 'zone'].map((t) => el('th', { text: t })))),
        el('tbody', {}, ...checks.sensitivity.map((s, i) => el('tr', {}, el('td', { text: s.channel ?? i }), el('td', { class: 'num', text: fmt(s.peak, 3) }),
          el('td', { class: 'num', text: fmt(s.freq_hz, 4) }), el('td', {}, el('span', { class: 'zone', dataset: { zone: s.zone || '' }, text: s.zone || '?' })))))));
    }
    box.replaceChildren(...parts);
    box.dataset.stable = String(!!stable);
  }

  hsvEmpty(note = 'no Hankel singular values: pick a PID + LQG controller') {
    makePlot($('hsv-plot'), { legend: { show: false }, scales: { x: { time: false } }, series: [{}, {}] }, [[], []]);
    $('hsv-plot').append(el('div', { class: 'note', text: note }));
    $('hsv-plot').dataset.points = '0';
  }

  renderHsv(design) {
    const plant = design && design.hsv_plant;
    const ctl = design && design.hsv_controller;
    if (!Array.isArray(plant) && !Array.isArray(ctl)) { this.hsvEmpty('this controller file has no Hankel singular values (a PID has none)'); return; }
    const n = Math.max((plant || []).length, (ctl || []).length);
    const x = Array.from({ length: n }, (_, i) => i + 1);
    const pad = (a) => logSafe(Array.from({ length: n }, (_, i) => (a && i < a.length ? a[i] : null)));
    const keep = design.reduced_order;
    makePlot($('hsv-plot'), {
      legend: { show: true },
      scales: { x: { time: false, range: [0.5, n + 0.5] }, y: { distr: 3, log: 10, range: logRange } },
      axes: [{ label: 'index', size: 30, labelSize: 16 }, { label: 'Hankel singular value', size: 50, labelSize: 16, values: logAxisValues }],
      series: [{ label: 'i' },
        { label: 'plant (balanced)', stroke: '#1f6feb', width: 1, points: { show: true, size: 6, fill: '#1f6feb' } },
        { label: 'controller', stroke: '#cf222e', width: 1, points: { show: true, size: 6, fill: '#cf222e' } }],
      hooks: {
        draw: [(u) => {
          if (!(keep > 0)) return;
          const xx = u.valToPos(keep + 0.5, 'x', true);
          const { ctx } = u;
          ctx.save();
          ctx.strokeStyle = '#57606a';
          ctx.setLineDash([4, 4]);
          ctx.beginPath();
          ctx.moveTo(xx, u.bbox.top);
          ctx.lineTo(xx, u.bbox.top + u.bbox.height);
          ctx.stroke();
          ctx.fillStyle = '#57606a';
          ctx.font = `${Math.round(10 * devicePixelRatio)}px system-ui`;
          ctx.fillText(`kept ${keep}`, xx + 4, u.bbox.top + 12 * devicePixelRatio);
          ctx.restore();
        }],
      },
    }, [x, pad(plant), pad(ctl)]);
    $('hsv-plot').dataset.points = String(n);
  }

  async activate() {
    const c = this.current;
    if (!c) return;
    const ok = await confirmDialog(`Activate controller #${c.id} "${c.name}" on the rig? The swap happens at a tick boundary after the daemon's stability check.`);
    if (!ok) return;
    const refusal = $('ctl-refusal');
    const done = $('ctl-activated');
    refusal.hidden = true;
    done.hidden = true;
    try {
      const { data } = await api(`/api/v1/controllers/${encodeURIComponent(c.id)}/activate`, { method: 'POST' });
      done.replaceChildren(el('h4', { text: `Controller #${c.id} is active` }),
        el('div', { text: `rig: ${data && data.lifecycle} · active ${data && data.active_controller ? `${data.active_controller.name} (#${data.active_controller.id})` : '?'}` }));
      done.hidden = false;
      status(`controller #${c.id} activated`, 'ok');
      this.app.emit('rig-refresh');
      await this.refresh();
    } catch (e) {
      if (!(e instanceof ApiError)) throw e;
      this.showRefusal(e);
    }
  }

  showRefusal(e) {
    const p = e.problem || {};
    const checks = p.checks || {};
    const poles = checks.poles || checks.unstable_poles || [];
    const box = $('ctl-refusal');
    box.replaceChildren(
      el('h4', { text: `Activation refused (${e.status || 'network'}${p.title ? ` ${p.title}` : ''})` }),
      el('div', { class: 'reason', text: p.reason || p.detail || 'no reason given' }),
      p.detail && p.reason && p.detail !== p.reason ? el('div', { class: 'muted', text: p.detail }) : null,
      checks.max_pole_modulus !== undefined ? el('div', { text: `max closed-loop pole |z| = ${fmt(checks.max_pole_modulus, 6)}` }) : null,
      poles.length ? el('div', { class: 'poles', text: `poles: ${poles.slice(0, 12).map(poleText).join(', ')}${poles.length > 12 ? ` … (${poles.length})` : ''}` }) : null,
      checks.iso14839_zone ? el('div', {}, 'ISO 14839-3 zone ', el('span', { class: 'zone', dataset: { zone: checks.iso14839_zone }, text: checks.iso14839_zone })) : null,
      checks.zones !== undefined ? el('div', { text: `sensitivity zones: ${zonesText(checks.zones)}` }) : null);
    box.dataset.status = String(e.status);
    box.hidden = false;
  }
}

function poleText(p) {
  if (Array.isArray(p)) return `${fmt(p[0], 4)}${p[1] >= 0 ? '+' : '−'}${fmt(Math.abs(p[1]), 4)}j`;
  if (p && typeof p === 'object') return `${fmt(p.re, 4)}${p.im >= 0 ? '+' : '−'}${fmt(Math.abs(p.im), 4)}j`;
  return String(p);
}

function zonesText(z) {
  if (typeof z === 'string') return z;
  if (!Array.isArray(z)) return JSON.stringify(z);
  return z.map((c, i) => (c && typeof c === 'object'
    ? `channel ${c.channel ?? i} ${c.zone ?? '?'} (peak ${fmt(c.peak, 3)} at ${fmt(c.freq_hz, 4)} Hz)`
    : String(c))).join('; ');
}
