// Dashboard entry point: the token (sessionStorage, sent as Bearer), the role from GET /api/v1/whoami (a
// viewer sees operator controls disabled), the tabs, the WebSocket stream, and the panels. window.__amb is
// the hook the browser tests (and a curious person in the devtools console) use.

import { api, getToken, setToken, status, problemLog } from './api.js';
import { Stream } from './stream.js';
import { Orbits } from './orbits.js';
import { RigPanel } from './rig.js';
import { RunupPanel } from './runups.js';
import { FrfPanel } from './frf.js';
import { CampbellPanel } from './campbell.js';
import { ControllersPanel } from './controllers.js';
import { RunsPanel } from './runs.js';
import { EventsPanel } from './events.js';

const $ = (id) => document.getElementById(id);

class App {
  constructor() {
    this.role = null;
    this.listeners = new Map();
    this.pointBuffer = new Map(); // run_id -> rows that arrived before a panel watched the run
    // the daemon's base rate (1 kHz): each frame is then one sample folded from the loop's frames of a
    // millisecond. At a lower rate the daemon keeps each channel's peak of a longer bucket separately, and
    // x and y of different instants draw an orbit as a square. The orbit view decimates by whole samples.
    this.stream = new Stream({ telemetryHz: 1000 });
    this.runPointsSeen = 0;
    this.stream.on('run_point', (m) => {
      this.runPointsSeen++;
      const id = String(m.run_id);
      if (!this.pointBuffer.has(id)) this.pointBuffer.set(id, []);
      const buf = this.pointBuffer.get(id);
      buf.push(m.row);
      if (buf.length > 20000) buf.shift();
      if (this.pointBuffer.size > 8) this.pointBuffer.delete(this.pointBuffer.keys().next().value);
    });
  }
  on(ev, fn) {
    if (!this.listeners.has(ev)) this.listeners.set(ev, new Set());
    this.listeners.get(ev).add(fn);
  }
  emit(ev, ...args) {
    for (const fn of this.listeners.get(ev) || []) {
      try { fn(...args); } catch (e) { status(`internal error in ${ev} handler: ${e.message}`, 'error', { sticky: true }); throw e; }
    }
  }
  takeBufferedPoints(id) {
    const rows = this.pointBuffer.get(String(id)) || [];
    this.pointBuffer.delete(String(id));
    return rows;
  }
  isOperator() { return this.role === 'operator'; }
  /** The stored controller's name, when the controllers list has it. */
  controllerName(id) {
    const list = (this.controllers && this.controllers.controllers) || [];
    const c = list.find((x) => String(x.id) === String(id));
    return c ? c.name : null;
  }

  async loadRole() {
    try {
      const { data } = await api('/api/v1/whoami');
      this.role = data && data.role ? data.role : null;
    } catch {
      this.role = null;  // 401: no or unknown token; the status bar says so
    }
    this.applyRole();
  }

  applyRole() {
    const role = this.role;
    document.body.dataset.role = role || 'none';
    const badge = $('role');
    badge.dataset.role = role || '';
    badge.textContent = `role: ${role || 'none (token?)'}`;
    const op = role === 'operator';
    for (const b of document.querySelectorAll('.operator-only button, button.operator-only')) {
      b.disabled = !op;
      b.title = op ? '' : 'operator role needed';
    }
    for (const i of document.querySelectorAll('.operator-only input')) i.disabled = !op;
    // the speed box belongs to the operator as well
    $('speed-input').disabled = !op;
    this.emit('role', role);
    if (this.rig && this.rig.state) this.rig.render(this.rig.state);
  }
}

function setupTabs(app) {
  const tabs = document.querySelectorAll('.tabs [data-tab]');
  const show = (name) => {
    for (const t of tabs) t.setAttribute('aria-selected', String(t.dataset.tab === name));
    for (const p of document.querySelectorAll('.panel')) p.hidden = p.dataset.panel !== name;
    app.currentTab = name;
    if (location.hash !== `#${name}`) history.replaceState(null, '', `#${name}`);
    app.emit('tab', name);
  };
  for (const t of tabs) t.addEventListener('click', () => show(t.dataset.tab));
  const initial = location.hash.slice(1);
  show([...tabs].some((t) => t.dataset.tab === initial) ? initial : 'rig');
  return show;
}

function setupToken(app) {
  const input = $('token-input');
  input.value = getToken();
  $('token-form').addEventListener('submit', async (ev) => {
    ev.preventDefault();
    setToken(input.value.trim());
    await app.loadRole();
    if (app.role) app.stream.reconnect(); else app.stream.close();
    await app.refreshAll();
    status(app.role ? `token accepted: ${app.role}` : 'token not accepted', app.role ? 'ok' : 'error', { sticky: !app.role });
  });
  $('token-clear').addEventListener('click', async () => {
    setToken('');
    input.value = '';
    await app.loadRole();
    if (app.role) app.stream.reconnect(); else { app.stream.close(); app.stream.setState('closed', 'no accepted token'); }
  });
}

async function main() {
  const t0 = performance.now();
  const app = new App();
  window.__amb = {
    app,
    ready: false,
    problems: problemLog,
    feedTelemetry: (msg) => app.stream.handle(msg),
    orbitPointCount: () => (app.orbits ? app.orbits.pointCount() : 0),
    orbitStats: () => (app.orbits ? app.orbits.stats() : null),
    streamStats: () => ({ state: app.stream.state, received: app.stream.received, lastSeq: app.stream.lastSeq, seqGaps: app.stream.seqGaps,
      telemetryHz: app.stream.subscribedHz }),
  };
  $('status-clear').addEventListener('click', () => status('', 'info'));
  const show = setupTabs(app);
  app.showTab = show;

  app.orbits = new Orbits({ root: $('orbits'), tracesRoot: $('traces'), capacity: 1000, sampleHz: 1000, clearanceBox: $('orbit-clearance'),
    isVisible: () => app.currentTab === 'rig' && !document.hidden });
  $('orbit-n').textContent = String(app.orbits.capacity);
  app.stream.on('telemetry', (m) => app.orbits.feedTelemetry(m));

  app.rig = new RigPanel({ stream: app.stream, app });
  app.events = new EventsPanel({ app, stream: app.stream });
  app.runs = new RunsPanel({ app });
  app.runups = new RunupPanel({ app });
  app.frf = new FrfPanel({ app });
  app.campbell = new CampbellPanel({ app });
  app.controllers = new ControllersPanel({ app });
  app.on('controllers', (list) => app.runups.refreshControllers(list));
  app.on('rig-refresh', () => app.rig.refresh());
  app.on('tab', (name) => { if (name === 'runs') app.runs.refresh(); });

  app.refreshAll = async () => {
    await Promise.allSettled([app.rig.refresh(), app.rig.refreshProfile(), app.events.refresh(), app.runs.refresh(), app.runups.refreshRuns(), app.frf.refreshRuns(),
      app.campbell.refreshModels(), app.controllers.refresh()]);
  };

  setupToken(app);
  // health needs no token: tells whether the daemon is there at all
  try {
    const { data } = await api('/api/v1/health');
    $('status-text').title = `ambd ${data.version || '?'}`;
  } catch { /* on the status bar */ }
  await app.loadRole();
  // without a role (401) the stream would be refused too: it connects once a token is accepted
  if (app.role) app.stream.connect(); else app.stream.setState('closed', 'no accepted token');
  await app.refreshAll();
  window.__amb.ready = true;
  window.__amb.readyMs = performance.now() - t0;
  document.body.dataset.ready = 'true';
  if ($('statusbar').dataset.level !== 'error') status(`ready in ${Math.round(performance.now())} ms`, 'ok');
}

main().catch((e) => {
  status(`dashboard failed to start: ${e && e.message}`, 'error', { sticky: true });
  throw e;
});
