// The rig's supervision events: the alarm banner at the top of every tab and the event log on the rig tab.
//
// Two sources feed both, and they do not arrive in a fixed order. The daemon stores an alarm (it becomes
// `rig.alarm` in GET /api/v1/rig) and then publishes it on the WebSocket ({type:"rig_event", event}); a
// rig state taken just before the alarm was stored can reach the page after the event. So a state that
// says `alarm: null` clears the banner only when its `alarm_cleared_through` (the newest event id at the
// last clear) covers the alarm shown: then the alarm was cleared, not yet unknown. Events without an id
// (the database failed) fall back to time: the banner trusts a live alarm until a rig state requested
// well after it (ALARM_SETTLE_MS) says there is none, or until this page clears the fault itself. The log is one list keyed by event id: the REST pages (newest first, paged by
// cursor) and the live events merge into it, so an event seen both ways shows once.

import { api, fmt, fmtTime, el, status } from './api.js';

const $ = (id) => document.getElementById(id);
const ALARM_SETTLE_MS = 1500;
const PAGE = 50;
const SEVERITY_RANK = { info: 0, warning: 1, alarm: 2 };

/** One line that says what happened: kind, cause, speed, controller. */
export function describeEvent(e) {
  if (!e) return '';
  const d = e.detail && typeof e.detail === 'object' ? e.detail : {};
  const ctl = e.controller ? `"${e.controller}" (#${e.controller_id ?? '?'})` : (e.controller_id ? `#${e.controller_id}` : null);
  const rpm = typeof e.speed_rpm === 'number' ? `at ${fmt(e.speed_rpm, 4)} rpm` : null;
  if (e.kind === 'fallback') {
    const from = d.from_controller ? `"${d.from_controller}" (#${d.from_controller_id ?? '?'})` : (d.from_controller_id ? `#${d.from_controller_id}` : 'the new controller');
    return [`fallback (${e.cause || 'cause?'}): ${from} fell back to ${ctl || 'the previous controller'}`, rpm].filter(Boolean).join(' ');
  }
  if (e.kind === 'trip') return [`trip (${e.cause || 'cause?'}): rotor set down`, rpm, ctl && `with ${ctl}`].filter(Boolean).join(' ');
  return [`${e.kind}${e.cause ? ` (${e.cause})` : ''}`, rpm, ctl && `controller ${ctl}`].filter(Boolean).join(' ');
}

function detailText(e) {
  const d = e.detail;
  if (d === null || d === undefined) return '';
  if (typeof d !== 'object') return String(d);
  const parts = [];
  if (d.reason) parts.push(`reason: ${d.reason}`);
  if (d.detail) parts.push(String(d.detail));
  if (d.from_controller || d.from_controller_id) parts.push(`from ${d.from_controller || ''} #${d.from_controller_id ?? '?'}`);
  if (d.source) parts.push(`source: ${d.source}`);
  if (d.fault && d.fault !== 'none') parts.push(`fault: ${d.fault}`);
  if (d.speed_rpm !== undefined) parts.push(`${fmt(d.speed_rpm, 4)} rpm`);
  if (parts.length) return parts.join(' · ');
  const rest = Object.entries(d).filter(([k]) => !['tick', 't_s', 'activation_id', 'from_counters'].includes(k));
  return rest.map(([k, v]) => `${k}: ${typeof v === 'object' ? JSON.stringify(v) : v}`).join(' · ');
}

export class EventsPanel {
  constructor({ app, stream }) {
    this.app = app;
    this.events = new Map();  // id -> event, every one this page has seen
    this.nextCursor = null;
    this.severity = '';
    this.liveAlarm = null;   // {event, receivedAt}: an alarm event from the stream, not yet in a rig state
    this.alarm = null;       // what the banner shows
    stream.on('rig_event', (m) => this.live(m.event));
    // after a reconnect the stream does not replay what it missed: the log asks REST again
    this.subscribedOnce = false;
    stream.on('subscribed', () => { if (this.subscribedOnce) this.refresh(); this.subscribedOnce = true; });
    app.on('rig', (s, meta) => this.rigState(s, meta));
    $('events-severity').addEventListener('change', () => { this.severity = $('events-severity').value; this.refresh(); });
    $('events-refresh').addEventListener('click', () => this.refresh());
    $('events-more').addEventListener('click', () => this.more());
    $('alarm-clear').addEventListener('click', () => this.clearFault());
  }

  passes(e) {
    if (!this.severity) return true;
    return (SEVERITY_RANK[e.severity] ?? 0) >= (SEVERITY_RANK[this.severity] ?? 0);
  }

  async refresh() {
    const sev = this.severity;
    try {
      const { data } = await api(`/api/v1/events?limit=${PAGE}${sev ? `&severity=${sev}` : ''}`);
      if (sev !== this.severity) return;  // the filter changed meanwhile: its own refresh draws
      this.events.clear();
      for (const e of (data && data.items) || []) this.events.set(String(e.id), e);
      this.nextCursor = data ? data.next_cursor : null;
    } catch { return; }
    this.renderLog();
  }

  async more() {
    if (!this.nextCursor) return;
    const sev = this.severity;
    try {
      const { data } = await api(`/api/v1/events?limit=${PAGE}&cursor=${encodeURIComponent(this.nextCursor)}${sev ? `&severity=${sev}` : ''}`);
      if (sev !== this.severity) return;
      for (const e of (data && data.items) || []) this.events.set(String(e.id), e);
      this.nextCursor = data ? data.next_cursor : null;
    } catch { return; }
    this.renderLog();
  }

  live(e) {
    if (!e || typeof e !== 'object') return;
    if (e.id !== null && e.id !== undefined && this.passes(e)) {
      this.events.set(String(e.id), e);
      this.renderLog();
    }
    if (e.severity === 'alarm') {
      this.liveAlarm = { event: e, receivedAt: performance.now() };
      this.showAlarm(e);
    }
  }

  /** A rig state, from a poll (meta.requestedAt: when it was asked for) or the stream. */
  rigState(s, meta = {}) {
    if (!s || !('alarm' in s)) return;
    if (s.alarm) {
      if (this.liveAlarm && !(Number(s.alarm.id) < Number(this.liveAlarm.event.id))) this.liveAlarm = null;
      this.showAlarm(this.liveAlarm ? this.liveAlarm.event : s.alarm);
      return;
    }
    const shownId = this.alarm && typeof this.alarm.id === "number" ? this.alarm.id : NaN;
    const through = Number(s.alarm_cleared_through);
    if (!meta.cleared && Number.isFinite(shownId) && Number.isFinite(through) && shownId > through) return;
    const asked = meta.requestedAt ?? performance.now();
    if (this.liveAlarm && !Number.isFinite(shownId) && asked < this.liveAlarm.receivedAt + ALARM_SETTLE_MS && !meta.cleared) return;
    this.liveAlarm = null;
    this.showAlarm(null);
  }

  showAlarm(e) {
    this.alarm = e;
    const banner = $('alarm-banner');
    if (!e) {
      banner.hidden = true;
      banner.dataset.kind = '';
      banner.dataset.eventId = '';
      return;
    }
    banner.dataset.kind = e.kind || '';
    banner.dataset.eventId = String(e.id ?? '');
    $('alarm-title').textContent = `ALARM: ${e.kind === 'fallback' ? 'FALLBACK' : e.kind === 'trip' ? 'TRIP' : String(e.kind || '').toUpperCase()}`;
    $('alarm-text').textContent = `${describeEvent(e)} · ${fmtTime(e.t)}${e.kind === 'trip' ? ' · clear the fault before levitating again' : ''}`;
    banner.hidden = false;
  }

  async clearFault() {
    try {
      const { data } = await api('/api/v1/rig/commands', { method: 'POST', body: { command: 'clear_fault' } });
      status('rig: clear_fault accepted', 'ok');
      this.liveAlarm = null;
      this.app.rig.render(data, { cleared: true });
    } catch { /* on the status bar */ }
  }

  renderLog() {
    const rows = [...this.events.values()].filter((e) => this.passes(e))
      .sort((a, b) => Number(b.id) - Number(a.id));
    const tbody = $('events-table').querySelector('tbody');
    tbody.replaceChildren(...(rows.length ? rows.map((e) => el('tr', { class: `sev-${e.severity || 'info'}`, dataset: { eventId: String(e.id), kind: e.kind || '', severity: e.severity || '' } },
      el('td', { text: fmtTime(e.t), title: e.t || '' }),
      el('td', {}, el('span', { class: 'sev', dataset: { severity: e.severity || 'info' }, text: e.severity || 'info' })),
      el('td', { text: e.kind || '' }),
      el('td', { text: e.cause || '' }),
      el('td', { class: 'num', text: typeof e.speed_rpm === 'number' ? fmt(e.speed_rpm, 4) : '-' }),
      el('td', { text: e.controller ? `${e.controller} (#${e.controller_id ?? '?'})` : (e.controller_id ? `#${e.controller_id}` : '-') }),
      el('td', { class: 'detail', text: detailText(e), title: e.detail ? JSON.stringify(e.detail) : '' })))
      : [el('tr', {}, el('td', { colspan: '7', class: 'muted', text: this.severity ? `no ${this.severity === 'alarm' ? 'alarm' : 'warning or alarm'} events` : 'no rig events yet' }))]));
    $('events-table').dataset.count = String(rows.length);
    $('events-more').hidden = !this.nextCursor;
  }
}
