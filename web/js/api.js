// REST client for ambd's /api/v1 (docs/API.md). Every failure, whether the network or an RFC 9457
// problem+json answer, goes to the status bar with the problem's title, detail and pointer, and is thrown
// as ApiError so the caller can show it where it belongs (a refusal box, a form field) as well.

const TOKEN_KEY = 'amb.token';

export function getToken() {
  try { return sessionStorage.getItem(TOKEN_KEY) || ''; } catch { return ''; }
}
export function setToken(token) {
  try {
    if (token) sessionStorage.setItem(TOKEN_KEY, token); else sessionStorage.removeItem(TOKEN_KEY);
  } catch { /* storage disabled: the token lives for this page only */ }
}

export class ApiError extends Error {
  constructor(method, path, status, problem) {
    const p = problem || {};
    super(`${method} ${path} -> ${status || 'network'}: ${p.title || ''}${p.detail ? ` (${p.detail})` : ''}`);
    this.method = method;
    this.path = path;
    this.status = status;
    this.problem = p;
  }
}

// ---- status bar -------------------------------------------------------------------------------------
const problems = [];  // every problem shown, newest last (window.__amb.problems, for tests and people)
let statusTimer = 0;

export function describeProblem(err) {
  const p = err.problem || {};
  const parts = [`${err.method} ${err.path}`, err.status ? `${err.status}` : 'network error'];
  if (p.title) parts.push(p.title);
  let text = parts.join(' · ');
  if (p.detail) text += `: ${p.detail}`;
  if (p.pointer) text += ` [at ${p.pointer}]`;
  if (p.reason && p.reason !== p.detail) text += ` — ${p.reason}`;
  return text;
}

export function status(text, level = 'info', { sticky = false } = {}) {
  const bar = document.getElementById('statusbar');
  const span = document.getElementById('status-text');
  if (!bar || !span) return;
  bar.dataset.level = level;
  span.textContent = text;
  span.title = text;
  clearTimeout(statusTimer);
  if (!sticky && level !== 'error') statusTimer = setTimeout(() => { bar.dataset.level = 'info'; }, 4000);
}

export function reportProblem(err) {
  const text = describeProblem(err);
  problems.push({ time: new Date().toISOString(), method: err.method, path: err.path, status: err.status,
    problem: err.problem, text });
  if (problems.length > 200) problems.shift();
  status(text, 'error', { sticky: true });
}
export function problemLog() { return problems; }

// ---- fetch wrapper ----------------------------------------------------------------------------------
/**
 * api(path, {method, body, quiet, headers}) -> {status, data, headers}
 * quiet: do not put a failure on the status bar (the caller shows it itself); 'quiet' is never used to hide
 * a failure, only to avoid showing it twice.
 */
export async function api(path, { method = 'GET', body, quiet = false, headers = {} } = {}) {
  const h = { Accept: 'application/json, application/problem+json', ...headers };
  const token = getToken();
  if (token) h.Authorization = `Bearer ${token}`;
  let payload;
  // ambd refuses (415) any POST that does not say JSON, also one without a body: that is what keeps
  // other pages' no-cors requests out (docs/API.md, "Browsers").
  if (method !== 'GET' && method !== 'HEAD') h['Content-Type'] = 'application/json';
  if (body !== undefined) payload = JSON.stringify(body);
  let res;
  try {
    res = await fetch(path, { method, headers: h, body: payload, cache: 'no-store' });
  } catch (e) {
    const err = new ApiError(method, path, 0, { title: 'network error', detail: String(e && e.message || e) });
    if (!quiet) reportProblem(err);
    throw err;
  }
  const ct = res.headers.get('content-type') || '';
  let data = null;
  let text = '';
  if (res.status !== 204) {
    text = await res.text().catch(() => '');
    if (ct.includes('json') && text) {
      try { data = JSON.parse(text); } catch { data = null; }
    }
  }
  if (!res.ok) {
    let problem = data && typeof data === 'object' ? data : null;
    if (!problem) {
      problem = { title: res.statusText || 'error', status: res.status,
        detail: ct.includes('problem+json') ? 'unparsable problem document' :
          `not a problem+json answer (content-type "${ct || 'none'}")${text ? `: ${text.slice(0, 200)}` : ''}` };
    }
    const err = new ApiError(method, path, res.status, problem);
    if (!quiet) reportProblem(err);
    throw err;
  }
  if (data === null && text && ct.includes('json')) {
    const err = new ApiError(method, path, res.status, { title: 'bad JSON', detail: 'the answer is not JSON' });
    if (!quiet) reportProblem(err);
    throw err;
  }
  return { status: res.status, data, headers: res.headers, text };
}

/** Every item of a paginated list route ({items, next_cursor}), up to max items. */
export async function listAll(path, { max = 500, limit = 100 } = {}) {
  const items = [];
  let cursor = null;
  for (;;) {
    const sep = path.includes('?') ? '&' : '?';
    const url = `${path}${sep}limit=${limit}${cursor ? `&cursor=${encodeURIComponent(cursor)}` : ''}`;
    const { data } = await api(url);
    const page = Array.isArray(data) ? data : (data && data.items) || [];
    items.push(...page);
    cursor = data && !Array.isArray(data) ? data.next_cursor : null;
    if (!cursor || items.length >= max || page.length === 0) break;
  }
  return items;
}

/** Downloads a route with the bearer token (an <a href> cannot carry one). */
export async function download(path, filename) {
  const h = {};
  const token = getToken();
  if (token) h.Authorization = `Bearer ${token}`;
  let res;
  try { res = await fetch(path, { headers: h }); } catch (e) {
    reportProblem(new ApiError('GET', path, 0, { title: 'network error', detail: String(e.message || e) }));
    return;
  }
  if (!res.ok) {
    let problem = null;
    try { problem = await res.json(); } catch { problem = { title: res.statusText } }
    reportProblem(new ApiError('GET', path, res.status, problem));
    return;
  }
  const blob = await res.blob();
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = filename;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

export function fmt(x, digits = 3) {
  if (x === null || x === undefined || Number.isNaN(x)) return '-';
  if (typeof x !== 'number') return String(x);
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e5 || a < 1e-3) return x.toExponential(digits - 1);
  return Number(x.toPrecision(digits)).toString();
}

export function fmtTime(s) {
  if (!s) return '-';
  const d = new Date(s);
  if (Number.isNaN(d.getTime())) return String(s);
  return d.toLocaleString(undefined, { month: 'short', day: 'numeric', hour: '2-digit', minute: '2-digit', second: '2-digit' });
}

export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === undefined || v === null || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else if (k === 'dataset') Object.assign(e.dataset, v);
    else if (k.startsWith('on')) e.addEventListener(k.slice(2), v);
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return e;
}
