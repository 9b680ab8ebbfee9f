// Runs: starting one (POST /api/v1/runs -> 202 + Location), watching it (run_progress / run_state /
// run_point events, with a GET /api/v1/runs/{id} poll so a dropped WebSocket cannot leave a panel stuck),
// and the runs list with state, provenance and result downloads.

import { api, listAll, download, fmt, fmtTime, el, status, reportProblem, ApiError } from './api.js';

export const TERMINAL = new Set(['completed', 'aborted', 'failed', 'interrupted']);

/** POST /api/v1/runs; resolves to the run id. Throws ApiError (already on the status bar). */
export async function startRun(body, progressBox) {
  // the box leaves the previous run's state at once, so nobody reads it as this run's
  setProgress(progressBox, { fraction: 0, label: `starting ${body.kind}…`, state: 'starting' });
  let res;
  try {
    res = await api('/api/v1/runs', { method: 'POST', body });
  } catch (e) {
    setProgress(progressBox, { fraction: 0, label: `${body.kind} refused: ${e.status || 'network'} ${(e.problem && (e.problem.detail || e.problem.title)) || ''}`, state: 'refused' });
    throw e;
  }
  let id = res.data && res.data.id;
  const loc = res.headers.get('Location');
  if ((id === undefined || id === null) && loc) id = decodeURIComponent(loc.split('/').pop());
  if (res.status !== 202) status(`POST /api/v1/runs answered ${res.status}, docs/API.md says 202`, 'error', { sticky: true });
  if (id === undefined || id === null) {
    const err = new ApiError('POST', '/api/v1/runs', res.status, { title: 'no run id', detail: 'neither a body id nor a Location header' });
    reportProblem(err);
    throw err;
  }
  return String(id);
}

export function setProgress(box, { fraction, label, state }) {
  if (!box) return;
  const bar = box.querySelector('.bar');
  const f = Math.max(0, Math.min(1, Number.isFinite(fraction) ? fraction : 0));
  bar.style.width = `${(f * 100).toFixed(1)}%`;
  box.querySelector('.label').textContent = label;
  box.dataset.state = state || '';
  box.dataset.fraction = String(f);
}

function progressLabel(id, state, p) {
  const parts = [`run #${id}`, state];
  if (p && Number.isFinite(p.done) && Number.isFinite(p.total)) parts.push(`${fmt(p.done, 4)}/${fmt(p.total, 4)}`);
  if (p && Number.isFinite(p.eta_s) && !TERMINAL.has(state)) parts.push(`eta ${fmt(p.eta_s, 2)} s`);
  return parts.join(' · ');
}

/**
 * Watches run `id`. Handlers: onPoint(row), onProgress({done,total,fraction,eta_s}, state), onDone(run).
 * Rows already buffered by the app for that run (they can arrive before POST answers) are replayed.
 */
export function watchRun(app, id, { progressBox, onPoint, onProgress, onDone } = {}) {
  id = String(id);
  let state = 'queued';
  let progress = null;
  let finished = false;
  const update = () => {
    setProgress(progressBox, { fraction: progress && (progress.fraction ?? (progress.total ? progress.done / progress.total : 0)),
      label: progressLabel(id, state, progress), state });
    if (onProgress) onProgress(progress, state);
  };
  const finish = async (run) => {
    if (finished) return;
    finished = true;
    stop();
    if (run.progress) progress = run.progress;
    state = run.state;
    if (state === 'completed') progress = { ...(progress || {}), fraction: 1 };
    update();
    if (state !== 'completed') {
      status(`run #${id} (${run.kind}) ${state}${run.error ? `: ${typeof run.error === 'string' ? run.error : (run.error.detail || run.error.title || JSON.stringify(run.error))}` : ''}`, 'error', { sticky: true });
    } else {
      status(`run #${id} (${run.kind}) completed`, 'ok');
    }
    app.emit('runs-changed');
    if (onDone) onDone(run);
  };
  const poll = async () => {
    try {
      const { data } = await api(`/api/v1/runs/${encodeURIComponent(id)}`, { quiet: pollFailed });
      pollFailed = false;
      if (data.progress) progress = data.progress;
      state = data.state || state;
      update();
      if (TERMINAL.has(state)) finish(data);
    } catch { pollFailed = true; }
  };
  let pollFailed = false;
  const offs = [
    app.stream.on('run_progress', (m) => {
      if (String(m.run_id) !== id || finished) return;
      progress = { done: m.done, total: m.total, eta_s: m.eta_s, fraction: m.total ? m.done / m.total : 0 };
      if (state === 'queued') state = 'running';
      update();
    }),
    app.stream.on('run_state', (m) => {
      if (String(m.run_id) !== id || finished) return;
      state = m.state;
      update();
      if (TERMINAL.has(state)) poll();
    }),
    app.stream.on('run_point', (m) => {
      if (String(m.run_id) !== id || finished) return;
      if (onPoint) onPoint(m.row);
    }),
  ];
  for (const row of app.takeBufferedPoints(id)) if (onPoint) onPoint(row);
  const timer = setInterval(poll, 1500);
  function stop() { clearInterval(timer); for (const off of offs) off(); }
  update();
  poll();
  return { id, stop, abort: () => abortRun(id) };
}

export async function abortRun(id) {
  try {
    await api(`/api/v1/runs/${encodeURIComponent(id)}/abort`, { method: 'POST' });
    status(`run #${id}: abort requested`, 'ok');
  } catch { /* on the status bar */ }
}

const resultCache = new Map();
/** GET /api/v1/runs/{id}/result, cached (results of finished runs do not change). */
export async function runResult(id) {
  id = String(id);
  if (!resultCache.has(id)) {
    const p = api(`/api/v1/runs/${encodeURIComponent(id)}/result`).then((r) => r.data);
    resultCache.set(id, p);
    p.catch(() => resultCache.delete(id));
  }
  return resultCache.get(id);
}

export async function listRuns(filterKind) {
  const items = await listAll('/api/v1/runs', { max: 500 });
  return filterKind ? items.filter((r) => r.kind === filterKind) : items;
}

function provenanceSummary(p) {
  if (!p || typeof p !== 'object') return '-';
  const parts = [];
  if (p.software) parts.push(`${p.software.name || ''} ${p.software.version || ''}`.trim());
  if (p.controller && p.controller.id !== undefined) parts.push(`controller #${p.controller.id}`);
  if (p.model && p.model.id !== undefined) parts.push(`model #${p.model.id}`);
  if (p.frf_run && p.frf_run.id !== undefined) parts.push(`FRF #${p.frf_run.id}`);
  if (p.params_hash) parts.push(`params ${String(p.params_hash).slice(0, 8)}`);
  return parts.join(' · ') || `${Object.keys(p).length} fields`;
}

export class RunsPanel {
  constructor({ app }) {
    this.app = app;
    this.cursor = null;
    this.rows = [];
    document.getElementById('runs-refresh').addEventListener('click', () => this.refresh());
    document.getElementById('runs-more').addEventListener('click', () => this.more());
    app.on('runs-changed', () => this.refresh({ quiet: true }));
    app.stream.on('run_state', () => this.scheduleRefresh());
  }

  scheduleRefresh() {
    clearTimeout(this.t);
    this.t = setTimeout(() => this.refresh({ quiet: true }), 300);
  }

  async refresh() {
    this.rows = [];
    this.cursor = null;
    await this.more();
  }

  async more() {
    try {
      const { data } = await api(`/api/v1/runs?limit=50${this.cursor ? `&cursor=${encodeURIComponent(this.cursor)}` : ''}`);
      const items = (data && data.items) || [];
      this.rows.push(...items);
      this.cursor = data && data.next_cursor;
      this.render();
    } catch { /* on the status bar */ }
  }

  render() {
    const tbody = document.querySelector('#runs-table tbody');
    tbody.replaceChildren(...this.rows.map((r) => {
      const id = encodeURIComponent(r.id);
      const p = r.progress || {};
      const frac = Number.isFinite(p.fraction) ? p.fraction : (p.total ? p.done / p.total : null);
      const done = r.state === 'completed';
      const abortBtn = el('button', { class: 'small-btn', text: 'Abort', disabled: !this.app.isOperator() || TERMINAL.has(r.state),
        onclick: () => abortRun(r.id) });
      return el('tr', { dataset: { runId: String(r.id), kind: r.kind, state: r.state } },
        el('td', { text: `#${r.id}` }),
        el('td', { text: r.kind }),
        el('td', {}, el('span', { class: 'state', dataset: { state: r.state }, text: r.state }), r.error ? el('div', { class: 'small check-bad', text: typeof r.error === 'string' ? r.error : (r.error.detail || r.error.title || '') }) : null),
        el('td', { text: frac === null ? '-' : `${Math.round(frac * 100)} %` }),
        el('td', { text: fmtTime(r.created_at) }),
        el('td', { text: fmtTime(r.finished_at) }),
        el('td', {}, el('details', { class: 'prov' }, el('summary', { text: provenanceSummary(r.provenance) }),
          el('pre', { text: JSON.stringify({ provenance: r.provenance, params: r.params }, null, 1) }))),
        el('td', {},
          el('a', { href: `/api/v1/runs/${id}/result?format=csv`, class: 'dl', dataset: { fmt: 'csv' }, 'aria-disabled': done ? null : 'true',
            onclick: (ev) => { ev.preventDefault(); if (done) download(`/api/v1/runs/${id}/result?format=csv`, `run-${r.id}-${r.kind}.csv`); }, text: 'CSV' }),
          ' ',
          el('a', { href: `/api/v1/runs/${id}/result`, class: 'dl', dataset: { fmt: 'json' }, 'aria-disabled': done ? null : 'true',
            onclick: (ev) => { ev.preventDefault(); if (done) download(`/api/v1/runs/${id}/result`, `run-${r.id}-${r.kind}.json`); }, text: 'JSON' })),
        el('td', {}, abortBtn));
    }));
    document.getElementById('runs-more').hidden = !this.cursor;
  }
}
