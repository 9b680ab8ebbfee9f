// WebSocket /api/v1/stream client. One handle() path for every server message, so that the tests' in-page
// feed (window.__amb.feedTelemetry) exercises exactly what a real telemetry frame goes through.
//
// Browsers cannot put an Authorization header on a WebSocket handshake, so with a token the URL carries it
// as ?access_token= (RFC 6750 section 2.3). Reconnects with a capped backoff; the connection badge in the
// top bar shows the state, and a lost connection is reported on the status bar.

import { getToken, status } from './api.js';

export class Stream {
  constructor({ telemetryHz = 60 } = {}) {
    this.telemetryHz = telemetryHz;
    this.handlers = new Map();  // type -> Set(fn)
    this.ws = null;
    this.backoffMs = 500;
    this.lastSeq = -1;
    this.seqGaps = 0;
    this.received = 0;
    this.state = 'connecting';
    this.stopped = false;
    this.pingTimer = 0;
  }

  on(type, fn) {
    if (!this.handlers.has(type)) this.handlers.set(type, new Set());
    this.handlers.get(type).add(fn);
    return () => this.handlers.get(type).delete(fn);
  }

  /** One parsed server message. */
  handle(msg) {
    if (!msg || typeof msg !== 'object') return;
    this.received++;
    if (msg.type === 'subscribed') this.subscribedHz = msg.telemetry_hz;
    if (typeof msg.seq === 'number') {
      if (this.lastSeq >= 0 && msg.seq <= this.lastSeq && msg.type !== 'hello') this.seqGaps++;
      this.lastSeq = msg.seq;
    }
    const set = this.handlers.get(msg.type);
    if (set) for (const fn of set) fn(msg);
    const any = this.handlers.get('*');
    if (any) for (const fn of any) fn(msg);
  }

  setState(state, detail) {
    this.state = state;
    const badge = document.getElementById('conn');
    if (badge) {
      badge.dataset.state = state;
      badge.textContent = `stream: ${state}`;
      badge.title = detail || 'WebSocket /api/v1/stream';
    }
  }

  url() {
    const proto = location.protocol === 'https:' ? 'wss:' : 'ws:';
    const token = getToken();
    return `${proto}//${location.host}/api/v1/stream${token ? `?access_token=${encodeURIComponent(token)}` : ''}`;
  }

  connect() {
    this.stopped = false;
    let ws;
    try {
      ws = new WebSocket(this.url());
    } catch (e) {
      this.setState('closed', String(e.message || e));
      this.scheduleReconnect();
      return;
    }
    this.ws = ws;
    this.lastSeq = -1;
    this.setState('connecting');
    ws.onopen = () => {
      this.backoffMs = 500;
      this.setState('open');
      this.send({ type: 'subscribe', telemetry_hz: this.telemetryHz, events: true });
      clearInterval(this.pingTimer);
      this.pingTimer = setInterval(() => this.send({ type: 'ping' }), 20000);
    };
    ws.onmessage = (ev) => {
      if (typeof ev.data !== 'string') return;  // binary sample frames: not used by the dashboard yet
      let msg;
      try { msg = JSON.parse(ev.data); } catch {
        status('stream: a server frame is not JSON', 'error', { sticky: true });
        return;
      }
      if (msg.type === 'error') {
        status(`stream error: ${msg.detail || msg.title || JSON.stringify(msg)}`, 'error', { sticky: true });
      }
      this.handle(msg);
    };
    ws.onclose = (ev) => {
      clearInterval(this.pingTimer);
      if (this.ws !== ws) return;
      this.ws = null;
      const why = `closed (code ${ev.code}${ev.reason ? `, ${ev.reason}` : ''})`;
      this.setState('closed', why);
      if (!this.stopped) {
        status(`stream /api/v1/stream ${why}; reconnecting`, 'error', { sticky: true });
        this.scheduleReconnect();
      }
    };
    ws.onerror = () => { /* onclose follows with the code */ };
  }

  scheduleReconnect() {
    if (this.stopped) return;
    const delay = this.backoffMs;
    this.backoffMs = Math.min(this.backoffMs * 2, 8000);
    setTimeout(() => { if (!this.stopped && !this.ws) this.connect(); }, delay);
  }

  reconnect() {
    this.close();
    this.connect();
  }

  close() {
    this.stopped = true;
    clearInterval(this.pingTimer);
    const ws = this.ws;
    this.ws = null;
    if (ws) ws.close(1000, 'client closing');
    this.setState('closed', 'closed by the page');
  }

  send(obj) {
    if (this.ws && this.ws.readyState === WebSocket.OPEN) this.ws.send(JSON.stringify(obj));
  }
}
