// Controllers: design (POST /api/v1/runs kind "design-lqg" | "design-pid", the request of
// schema/design_request.schema.json with the paper's Table 2 weights as defaults), the stored controllers,
// a controller's checks (closed-loop poles, margins, ISO 14839-3 zone) and Hankel singular values, and
// activation on the rig after a confirmation. Two sets of checks are shown, each labelled with what it was
// computed on: the controller file's own (the plant it was designed for) and the daemon's activation check
// (the running rig profile). The outcome of an activation -- accepted, needs an override, refused -- is shown
// in full next to the button (js/activation.js), with the override flow when the daemon allows one.

import { api, fmt, fmtTime, el, status, ApiError } from './api.js';
import { isUnstable, zoneBadge, poleText, acceptedBox, refusalBox, askOverrideReason, channelTable } from './activation.js';
import { makePlot, logSafe, logAxisValues, logRange, channelName } from './plots.js';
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
    this.rigChecks = new Map();  // controller id -> the last activation check the daemon answered for it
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
    this.renderChecks(file.checks, file.design, { ...file, id: c.id });
    this.renderHsv(file.design);
    this.updateButtons();
  }

  renderChecks(checks, design, file) {
    const box = $('ctl-checks');
    const parts = [];
    if (!checks) {
      parts.push(el('p', { class: 'muted', text: 'this controller file carries no checks' }));
    } else {
      const unstable = isUnstable(checks);
      const zone = checks.iso14839_zone;
      const maxMod = checks.max_pole_modulus ?? (checks.stability && checks.stability.max_modulus);
      parts.push(el('h3', { text: 'Checks on the designed-for plant' }),
        el('p', { class: 'small muted', text: `from the controller file (${file.plant_hash ? `plant ${file.plant_hash}` : 'the plant of its design'}${design && design.preset ? `, preset ${design.preset}` : ''}); the rig that runs may differ -- its own check is made on activation` }),
        el('p', { class: 'checks-summary' },
          el('span', { class: unstable ? 'check-bad' : 'check-ok', text: unstable ? 'closed loop UNSTABLE' : 'closed loop stable' }),
          ` · max closed-loop pole |z| = ${fmt(maxMod, 6)}`,
          ' · ISO 14839-3 zone (designed-for plant) ', zoneBadge(zone, { unstable })));
      if (design) {
        parts.push(el('p', { class: 'small muted', text: [design.preset && `preset ${design.preset}`, design.full_order !== undefined && `order ${design.full_order} -> ${design.reduced_order}`,
          design.error_bound !== undefined && `reduction bound ${fmt(design.error_bound, 3)}`, design.hinf_error !== undefined && `H∞ error ${fmt(design.hinf_error, 3)}`,
          file.plant_hash && `plant ${file.plant_hash}`].filter(Boolean).join(' · ') }));
      }
      const poles = checks.unstable_poles || [];
      if (poles.length) {
        parts.push(el('h3', { text: `Unstable closed-loop poles (z-plane, ${poles.length})` }),
          el('p', { class: 'small', text: poles.slice(0, 12).map((p) => poleText(p)).join(', ') + (poles.length > 12 ? ' …' : '') }));
      }
      if (Array.isArray(checks.margins)) {
        parts.push(el('h3', { text: `Margins per channel (designed-for plant${checks.margins.length === 2 ? ', one plane: x and y alike' : ''})` }), el('table', { class: 'compact' },
          el('thead', {}, el('tr', {}, ...['channel', 'gain margin', 'lower GM', 'phase margin °', 'delay margin ms'].map((t) => el('th', { text: t })))),
          el('tbody', {}, ...checks.margins.map((m, i) => el('tr', {}, el('td', { class: 'channel-name', text: channelName(m.channel ?? i, checks.margins.length) }),
            el('td', { class: 'num', text: fmt(m.gain_margin, 3) }), el('td', { class: 'num', text: fmt(m.gain_margin_lower, 3) }),
            el('td', { class: 'num', text: fmt(m.phase_margin_deg, 3) }), el('td', { class: 'num', text: fmt(m.delay_margin_s * 1000, 3) }))))));
      }
      if (Array.isArray(checks.sensitivity)) {
        parts.push(el('h3', { text: `Sensitivity peaks, ISO 14839-3 (designed-for plant${checks.sensitivity.length === 2 ? ', one plane: x and y alike' : ''})` }), el('table', { class: 'compact' },
          el('thead', {}, el('tr', {}, ...['channel', 'peak', 'at Hz', 'zone'].map((t) => el('th', { text: t })))),
          el('tbody', {}, ...checks.sensitivity.map((s, i) => el('tr', {}, el('td', { class: 'channel-name', text: channelName(s.channel ?? i, checks.sensitivity.length) }), el('td', { class: 'num', text: fmt(s.peak, 3) }),
            el('td', { class: 'num', text: fmt(s.freq_hz, 4) }), el('td', {}, zoneBadge(s.zone, { unstable })))))));
      }
      box.dataset.stable = String(!unstable);
    }
    const rig = this.rigChecks.get(String(file.id ?? (this.current && this.current.id)));
    if (rig) {
      const unstable = isUnstable(rig);
      parts.push(el('h3', { text: 'On the running rig (last activation check)' }),
        el('p', { class: 'small' }, `${rig.decision || '?'}${rig.reason ? ` · ${rig.reason}` : ''} · profile ${rig.profile ? `${rig.profile.name} (${rig.profile.source})` : '?'} · zone (running rig) `,
          zoneBadge(rig.iso14839_zone, { unstable })),
        Array.isArray(rig.channels) && rig.channels.length ? channelTable(rig.channels, { unstable }) : el('p', { class: 'small muted', text: 'no per-channel margins (the loop is unstable on the rig)' }));
    }
    box.replaceChildren(...parts);
    if (!checks) delete box.dataset.stable;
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
    const ok = await confirmDialog(`Activate controller #${c.id} "${c.name}" on the rig? The daemon checks it on the running rig profile first; the swap happens at a tick boundary.`);
    if (!ok) return;
    await this.postActivation(c, {});
  }

  async postActivation(c, body, { afterOverride = false } = {}) {
    $('ctl-refusal').hidden = true;
    $('ctl-activated').hidden = true;
    $('ctl-activate').disabled = true;
    try {
      const { data } = await api(`/api/v1/controllers/${encodeURIComponent(c.id)}/activate`, { method: 'POST', body });
      if (data && data.activation_check) this.rigChecks.set(String(c.id), data.activation_check);
      acceptedBox(c, data);
      status(`controller #${c.id} activated${body.override ? ' with override' : ''}`, 'ok');
      this.app.emit('rig-refresh');
      await this.refresh();
    } catch (e) {
      if (!(e instanceof ApiError)) throw e;
      const p = e.problem || {};
      if (p.checks) this.rigChecks.set(String(c.id), { ...p.checks, decision: p.decision, reason: p.reason, channels: p.checks.zones });
      refusalBox(e, { afterOverride, onOverride: p.decision ? (problem) => this.override(c, problem) : null });
    } finally {
      this.updateButtons();
      if (this.current && String(this.current.id) === String(c.id)) {
        const file = c.file || {};
        this.renderChecks(file.checks, file.design, { ...file, id: c.id });
      }
    }
  }

  async override(c, problem) {
    const reason = await askOverrideReason(c, problem);
    if (!reason) return;
    await this.postActivation(c, { override: { reason } }, { afterOverride: true });
  }
}
