// Rig panel: lifecycle, speed, active controller, interlocks, latched faults and the RT loop statistics
// (GET /api/v1/rig, kept fresh by rig_state events and a 1 s poll for the counters), and the operator's
// commands (POST /api/v1/rig/commands).

import { api, fmt, status, el } from './api.js';

const $ = (id) => document.getElementById(id);

export class RigPanel {
  constructor({ stream, app }) {
    this.app = app;
    this.state = null;
    stream.on('rig_state', (m) => this.render(m.state || m));
    // Telemetry can arrive at 1 kHz: it only notes the latest speed (written once per animation frame) and,
    // when its lifecycle disagrees with the last rig state, asks for the state again at most twice a second.
    this.liveSpeed = null;
    this.speedFramePending = false;
    this.lastLifecycleRefresh = 0;
    stream.on('telemetry', (m) => {
      if (typeof m.speed_rpm === 'number') {
        this.liveSpeed = m.speed_rpm;
        if (!this.speedFramePending) {
          this.speedFramePending = true;
          requestAnimationFrame(() => { this.speedFramePending = false; $('rig-speed').textContent = fmt(this.liveSpeed, 4); });
        }
      }
      if (m.lifecycle && this.state && m.lifecycle !== this.state.lifecycle && !this.refreshing) {
        const now = performance.now();
        if (now - this.lastLifecycleRefresh > 500) { this.lastLifecycleRefresh = now; this.refresh({ quiet: true }); }
      }
    });
    for (const b of document.querySelectorAll('[data-cmd]')) {
      b.addEventListener('click', () => this.command({ command: b.dataset.cmd }));
    }
    $('speed-form').addEventListener('submit', (ev) => {
      ev.preventDefault();
      const rpm = Number($('speed-input').value);
      this.command({ command: 'speed', speed_rpm: rpm });
    });
    this.pollTimer = setInterval(() => { if (!document.hidden) this.refresh({ quiet: true }); }, 1000);
  }

  async refresh({ quiet = false } = {}) {
    if (this.refreshing) return this.refreshing;
    this.refreshing = (async () => {
      try {
        const { data } = await api('/api/v1/rig', { quiet: quiet && this.lastPollFailed });
        this.lastPollFailed = false;
        this.render(data);
      } catch {
        this.lastPollFailed = true;  // shown once on the status bar; polling goes on quietly until it recovers
      } finally {
        this.refreshing = null;
      }
    })();
    return this.refreshing;
  }

  async command(body) {
    try {
      const { data } = await api('/api/v1/rig/commands', { method: 'POST', body });
      status(`rig: ${body.command}${body.speed_rpm !== undefined ? ` ${body.speed_rpm} rpm` : ''} accepted`, 'ok');
      this.render(data);
    } catch { /* on the status bar */ }
  }

  render(s) {
    if (!s || typeof s !== 'object') return;
    this.state = s;
    const lc = $('rig-lifecycle');
    lc.textContent = s.lifecycle ?? '?';
    lc.dataset.lifecycle = s.lifecycle ?? '';
    $('rig-speed').textContent = fmt(s.speed_rpm, 4);
    $('rig-speed-cmd').textContent = fmt(s.speed_command_rpm, 4);
    const ac = s.active_controller;
    $('rig-controller').textContent = ac ? `${ac.name ?? '?'} (#${ac.id ?? '-'})` : 'none';
    $('rig-backend').textContent = s.backend ?? '-';
    $('rig-run').textContent = s.run_id ? `run #${s.run_id}` : 'none';

    // Interlocks: what currently stops an operator's command. The contract has no field of that name; these
    // are the conditions docs/API.md states (a rig-time run owns the rig; a latched fault blocks levitation).
    const locks = [];
    if (s.run_id) locks.push(`run #${s.run_id} owns the rig (commands answer 409)`);
    if (s.lifecycle === 'fault') locks.push('fault latched: clear it before levitating');
    if (s.lifecycle === 'unconfigured') locks.push('rig not configured');
    if (Array.isArray(s.interlocks)) for (const i of s.interlocks) locks.push(typeof i === 'string' ? i : JSON.stringify(i));
    $('rig-interlocks').textContent = locks.length ? locks.join('; ') : 'none';

    const faults = (Array.isArray(s.faults) ? s.faults : []).filter((f) => f && f !== 'none');
    if (s.fault && s.fault !== 'none' && !faults.includes(s.fault)) faults.unshift(s.fault);
    const fbox = $('rig-faults');
    fbox.replaceChildren(faults.length
      ? el('ul', { class: 'fault-list' }, ...faults.map((f) => el('li', { text: typeof f === 'string' ? f : JSON.stringify(f) })))
      : 'none');

    const rt = s.rt || {};
    const us = (ns) => (typeof ns === 'number' ? fmt(ns / 1000, 3) : '-');
    const pol = rt.policy;
    $('rt-policy').textContent = pol && typeof pol === 'object'
      ? (pol.summary || [pol.policy, pol.priority && `prio ${pol.priority}`].filter(Boolean).join(' ')) + (pol.sched_error ? ` (${pol.sched_error})` : '')
      : (pol ?? '-');
    $('rt-ticks').textContent = rt.ticks ?? '-';
    $('rt-overruns').textContent = rt.overruns ?? '-';
    $('rt-trips').textContent = s.trips ?? '-';
    $('rt-maxconsec').textContent = rt.max_consecutive_overruns ?? '-';
    $('rt-missed').textContent = rt.missed_periods ?? '-';
    $('rt-dropped').textContent = s.telemetry_dropped ?? '-';
    const w = rt.wake_latency_ns || {}, c = rt.compute_ns || {};
    $('rt-wake-p50').textContent = us(w.p50); $('rt-wake-p99').textContent = us(w.p99); $('rt-wake-max').textContent = us(w.max);
    $('rt-comp-p50').textContent = us(c.p50); $('rt-comp-p99').textContent = us(c.p99); $('rt-comp-max').textContent = us(c.max);

    // Commands the rig's state does not allow are disabled too (the daemon still decides).
    if (this.app.isOperator()) {
      $('cmd-clear').disabled = !(s.lifecycle === 'fault' || faults.length);
    }
    this.app.emit('rig', s);
  }
}
