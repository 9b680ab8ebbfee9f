// Browser-test harness: a REAL ambd on a free loopback port (`ambd --port 0 --db <tmp> --web <repo>/web`,
// which prints {"listening":"http://127.0.0.1:PORT"} on stdout) and Debian's chromium driven by
// playwright-core. No mock server: every test talks to the daemon the dashboard ships with.
//
// Environment: AMB_AMBD (daemon binary, default <repo>/build/daemon/ambd), AMB_CHROMIUM (default
// /usr/bin/chromium). Screenshots and perf.json go to tests/browser/out/ (gitignored).

import { spawn, execFile } from 'node:child_process';
import { mkdtempSync, mkdirSync, rmSync, existsSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { before, after } from 'node:test';

export const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../../..');
export const AMBD = process.env.AMB_AMBD || path.join(REPO, 'build/daemon/ambd');
export const CHROMIUM = process.env.AMB_CHROMIUM || '/usr/bin/chromium';
export const OUT = path.join(REPO, 'tests/browser/out');
export const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

mkdirSync(OUT, { recursive: true });

/** Starts ambd; resolves to {url, db, token(role), stop(), log()}. */
export async function startDaemon({ auth = false, extraArgs = [] } = {}) {
  if (!existsSync(AMBD)) {
    throw new Error(`ambd binary not found at ${AMBD}: build the daemon (cmake target ambd) or set AMB_AMBD`);
  }
  const dir = mkdtempSync(path.join(tmpdir(), 'ambd-browser-'));
  const db = path.join(dir, 'amb.db');
  const args = ['--port', '0', '--db', db, '--web', path.join(REPO, 'web'), ...(auth ? ['--auth'] : []), ...extraArgs];
  const proc = spawn(AMBD, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  let stderr = '';
  let stdout = '';
  proc.stderr.on('data', (d) => { stderr += d; if (stderr.length > 200000) stderr = stderr.slice(-100000); });
  const url = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`ambd printed no {"listening":...} line within 20 s; stdout: ${stdout.slice(0, 500)} stderr: ${stderr.slice(-2000)}`)), 20000);
    proc.on('error', (e) => { clearTimeout(timer); reject(e); });
    proc.on('exit', (code, sig) => { clearTimeout(timer); reject(new Error(`ambd exited (${code ?? sig}) before listening: ${stderr.slice(-2000)}`)); });
    proc.stdout.on('data', (d) => {
      stdout += d;
      const nl = stdout.indexOf('\n');
      if (nl < 0) return;
      clearTimeout(timer);
      try {
        const line = JSON.parse(stdout.slice(0, nl));
        if (!line.listening) throw new Error('no "listening" field');
        resolve(line.listening.replace(/\/$/, ''));
      } catch (e) {
        reject(new Error(`ambd's first stdout line is not {"listening":URL}: ${stdout.slice(0, nl)} (${e.message})`));
      }
    });
  });
  proc.removeAllListeners('exit');
  let exited = false;
  proc.on('exit', () => { exited = true; });
  return {
    url, db, proc,
    log: () => stderr,
    async token(role) {
      const out = await new Promise((resolve, reject) => {
        execFile(AMBD, ['token', 'create', '--role', role, '--db', db], { timeout: 20000 }, (err, so, se) => {
          if (err) reject(new Error(`ambd token create --role ${role} failed: ${err.message} ${se}`)); else resolve(so);
        });
      });
      const lines = String(out).split('\n').map((l) => l.trim()).filter(Boolean);
      if (!lines.length) throw new Error('ambd token create printed nothing');
      return lines[lines.length - 1];
    },
    async stop() {
      if (!exited) {
        proc.kill('SIGTERM');
        const t = setTimeout(() => proc.kill('SIGKILL'), 5000);
        await new Promise((r) => (exited ? r() : proc.once('exit', r)));
        clearTimeout(t);
      }
      rmSync(dir, { recursive: true, force: true });
    },
  };
}

export async function launchBrowser() {
  if (!existsSync(CHROMIUM)) throw new Error(`chromium not found at ${CHROMIUM}: apt-get install -y chromium`);
  return chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS });
}

/**
 * Opens the dashboard in a fresh context; waits for window.__amb.ready. Returns {page, context, errors}:
 * errors collects console errors and uncaught page errors for the whole life of the page.
 */
export async function openDashboard(browser, daemon, { viewport = { width: 1366, height: 768 }, token, hash = '' } = {}) {
  const context = await browser.newContext({ viewport });
  if (token) await context.addInitScript((t) => sessionStorage.setItem('amb.token', t), token);
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push({ kind: 'console', text: m.text(), url: (m.location() || {}).url }); });
  page.on('pageerror', (e) => errors.push({ kind: 'pageerror', text: String((e && e.stack) || e) }));
  await page.goto(`${daemon.url}/${hash}`);
  await page.waitForFunction(() => window.__amb && window.__amb.ready === true, null, { timeout: 20000 });
  return { page, context, errors };
}

/**
 * The errors a test did not expect. A response with an error status makes Chromium log "Failed to load
 * resource: ... status of NNN"; a test that provokes a 409 or 403 on purpose lists those statuses.
 */
export function unexpectedErrors(errors, allowedStatuses = []) {
  return errors.filter((e) => {
    const m = /Failed to load resource: the server responded with a status of (\d+)/.exec(e.text);
    return !(m && allowedStatuses.includes(Number(m[1])));
  });
}

export async function problems(page) {
  return page.evaluate(() => window.__amb.problems());
}

export async function shot(page, name) {
  const file = path.join(OUT, `${name}.png`);
  // a full-page capture would freeze the sticky status bar over the middle of the page: let it sit at the end
  await page.evaluate(() => { document.getElementById('statusbar').style.position = 'static'; });
  await page.screenshot({ path: file, fullPage: true });
  await page.evaluate(() => { document.getElementById('statusbar').style.position = ''; });
  return file;
}

export async function showTab(page, tab) {
  await page.click(`.tabs [data-tab="${tab}"]`);
  await page.waitForSelector(`#panel-${tab}:not([hidden])`);
}

/** Merges fields into tests/browser/out/perf.json. */
export function recordPerf(fields) {
  const file = path.join(OUT, 'perf.json');
  let cur = {};
  try { cur = JSON.parse(readFileSync(file, 'utf8')); } catch { cur = {}; }
  Object.assign(cur, fields, { updated_at: new Date().toISOString() });
  writeFileSync(file, `${JSON.stringify(cur, null, 2)}\n`);
  return file;
}

/** REST from the test process (not the page), with an optional bearer token. */
export async function rest(daemon, method, route, { body, token } = {}) {
  const headers = { Accept: 'application/json' };
  if (token) headers.Authorization = `Bearer ${token}`;
  if (body !== undefined || method === 'POST') headers['Content-Type'] = 'application/json';  // ambd: 415 otherwise
  const res = await fetch(`${daemon.url}${route}`, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  const text = await res.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch { data = null; }
  return { status: res.status, data, text, headers: res.headers };
}

/**
 * Waits until the progress box reaches a terminal state; fails with what the status bar and the last
 * problem say when a run cannot start (an unknown run kind answers 404/422) or ends other than completed.
 */
export async function waitRunDone(page, progressSel, { kind, timeoutMs = 240000, problemsBefore = 0 } = {}) {
  const deadline = Date.now() + timeoutMs;
  for (;;) {
    const st = await page.evaluate(({ sel, n }) => {
      const box = document.querySelector(sel);
      const probs = window.__amb.problems().slice(n).filter((p) => p.method === 'POST' && p.path.startsWith('/api/v1/runs'));
      return { state: box.dataset.state, label: box.textContent.trim(), postProblem: probs[0] || null,
        status: document.getElementById('status-text').textContent };
    }, { sel: progressSel, n: problemsBefore });
    if (st.postProblem) {
      const p = st.postProblem;
      const hint = p.status === 404 || p.status === 422
        ? ` -- the daemon does not accept run kind "${kind}" (is it registered in codec::run_kinds()?)` : '';
      throw new Error(`POST /api/v1/runs (kind ${kind}) was refused: ${p.text}${hint}`);
    }
    if (['completed', 'failed', 'aborted', 'interrupted'].includes(st.state)) {
      if (st.state !== 'completed') throw new Error(`${kind} run ended ${st.state}: ${st.label}; status bar: ${st.status}`);
      return st;
    }
    if (Date.now() > deadline) throw new Error(`${kind} run not finished after ${timeoutMs / 1000} s: ${st.label}; status bar: ${st.status}`);
    await page.waitForTimeout(250);
  }
}

/** Names of the run kinds the daemon's OpenAPI document mentions (best effort, for messages). */
export async function openapiMentions(daemon, word) {
  try {
    const r = await rest(daemon, 'GET', '/api/v1/openapi.json');
    return r.status === 200 && r.text.includes(`"${word}"`);
  } catch { return false; }
}

/**
 * One daemon, one browser and the dashboard for a test file: registers node:test's before/after and returns
 * the object they fill ({daemon, browser, page, context, errors}), to read inside the tests.
 */
export function useDashboard({ hash = '', daemonOptions = {} } = {}) {
  const s = {};
  before(async () => {
    s.daemon = await startDaemon(daemonOptions);
    s.browser = await launchBrowser();
    Object.assign(s, await openDashboard(s.browser, s.daemon, { hash }));
  });
  after(async () => {
    if (s.context) await s.context.close();
    if (s.browser) await s.browser.close();
    if (s.daemon) await s.daemon.stop();
  });
  return s;
}
