// Rig panel: lifecycle, speed, stop state, active controller, trial window, pacing, interlocks, latched
// faults and the RT loop statistics (GET /api/v1/rig, kept fresh by rig_state events and a 1 s poll: the
// stream sends no rig_state for the stop ramp, the trial countdown or the counters), the operator's
// commands (POST /api/v1/rig/commands: levitate, speed, stop, emergency_stop, clear_fault), and the rig
// profile the activation checks judge (GET/PUT /api/v1/rig/profile), which an operator can switch to a
// completed validation run's model.

import { api, listAll, fmt, status, el } from './api.js';

const $ = (id) => document.getElementById(id);

export class RigPanel {
  constructor({ stream, app }) {
    this.app = app;
    this.state = null;
    stream.on('rig_state', (m) => this.render(m.state || m));
    stream.on('run_state', (m) => { if (m.state === 'completed') this.refreshValidations(); });
    app.on('runs-changed', () => this.refreshValidations());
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
    $('profile-run').addEventListener('change', () => this.updateProfileButtons());
    $('profile-form').addEventListener('submit', (ev) => {
      ev.preventDefault();
      const id = Number($('profile-run').value);
      if (id) this.putProfile({ validation_run_id: id }, `validation run #${id}`);
    });
    $('profile-reset').addEventListener('click', () => this.putProfile({ reset: true }, 'the configured model'));
    app.on('role', () => this.updateProfileButtons());
    // 1 s normally; 4 per second while something counts down that the stream does not announce (a stop
    // ramp, a trial window) and just after a command, so the page shows it while it lasts
    this.lastPoll = 0;
    this.fastUntil = 0;
    this.pollTimer = setInterval(() => {
      if (document.hidden) return;
      const now = performance.now();
      if (now - this.lastPoll >= (this.transient || now < this.fastUntil ? 250 : 1000)) {
        this.lastPoll = now;
        this.refresh({ quiet: true });
      }
    }, 250);
  }

  async refresh({ quiet = false } = {}) {
    if (this.refreshing) return this.refreshing;
    this.refreshing = (async () => {
      const requestedAt = performance.now();
      try {
        const { data } = await api('/api/v1/rig', { quiet: quiet && this.lastPollFailed });
        this.lastPollFailed = false;
        this.render(data, { requestedAt });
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
      const requestedAt = performance.now();
      const { data } = await api('/api/v1/rig/commands', { method: 'POST', body });
      this.fastUntil = performance.now() + 2000;  // the loop takes the command at its next tick
      status(`rig: ${body.command}${body.speed_rpm !== undefined ? ` ${body.speed_rpm} rpm` : ''} accepted`, 'ok');
      this.render(data, { requestedAt, cleared: body.command === 'clear_fault' });
    } catch { /* on the status bar */ }
  }

  async refreshProfile() {
    try {
      const { data } = await api('/api/v1/rig/profile');
      this.renderProfile(data);
    } catch { /* on the status bar */ }
    await this.refreshValidations();
  }

  async refreshValidations() {
    let runs;
    try { runs = await listAll('/api/v1/runs?state=completed', { max: 300 }); } catch { return; }
    const vals = runs.filter((r) => r.kind === 'validation' && r.state === 'completed');
    const sel = $('profile-run');
    const keep = sel.value;
    sel.replaceChildren(el('option', { value: '', text: vals.length ? '(completed validation run)' : '(no completed validation run)' }),
      ...vals.map((r) => el('option', { value: String(r.id), text: `validation #${r.id}${r.frf_run_id ? ` of FRF #${r.frf_run_id}` : ''}` })));
    if (vals.some((r) => String(r.id) === keep)) sel.value = keep;
    this.updateProfileButtons();
  }

  updateProfileButtons() {
    const op = this.app.isOperator();
    $('profile-use').disabled = !(op && $('profile-run').value);
    $('profile-reset').disabled = !op;
    $('profile-run').disabled = !op;
  }

  async putProfile(body, what) {
    try {
      const { data } = await api('/api/v1/rig/profile', { method: 'PUT', body });
      this.renderProfile(data);
      status(`rig profile: now ${what} (${data && data.source})`, 'ok');
    } catch { /* on the status bar */ }
  }

  renderProfile(p) {
    const box = $('rig-profile');
    if (!p || typeof p !== 'object') { box.textContent = '-'; return; }
    this.profile = p;
    box.dataset.source = p.source || '';
    const loop = p.loop || {};
    box.replaceChildren(
      el('div', {}, el('strong', { text: p.name || '?' }), ' · source ', el('span', { class: 'profile-source', text: p.source || '?' }),
        p.configured_source && p.configured_source !== p.source ? el('span', { class: 'muted', text: ` (configured: ${p.configured_source})` }) : null),
      el('div', { class: 'muted', text: [p.kx_scale !== undefined && `kx ×${fmt(p.kx_scale, 4)}`, p.ki_scale !== undefined && `ki ×${fmt(p.ki_scale, 4)}`,
        loop.delay_s !== undefined && `delay ${fmt(loop.delay_s * 1000, 3)} ms`, p.max_speed_rpm !== undefined && `max ${fmt(p.max_speed_rpm, 5)} rpm`]
        .filter(Boolean).join(' · ') }));
  }

  render(s, meta = {}) {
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
    const stop = s.stop || 'none';
    const stopEl = $('rig-stop');
    stopEl.dataset.stop = stop;
    const up = s.lifecycle === 'levitated';
    stopEl.textContent = stop === 'ramp' ? (up ? 'ramp: slowing down, sets down at rest' : 'ramp: done, rotor set down at rest')
      : stop === 'emergency' ? (up ? 'emergency: setting down now' : 'emergency: rotor set down') : 'none';
    const trial = s.trial || {};
    this.transient = (stop === 'ramp' && up) || !!trial.active;
    const trialEl = $('rig-trial');
    trialEl.dataset.active = String(!!trial.active);
    if (trial.active) {
      const prev = trial.previous_controller_id;
      const name = prev !== null && prev !== undefined ? this.app.controllerName(prev) : null;
      trialEl.textContent = `active, ${fmt(trial.remaining_s, 3)} s left · falls back to ${prev !== null && prev !== undefined ? `${name ? `${name} ` : ''}(#${prev})` : '?'}`;
    } else {
      trialEl.textContent = s.trial ? 'inactive' : '-';
    }
    const rtInfo = s.rt || {};
    const pacingEl = $('rig-pacing');
    pacingEl.dataset.pacing = rtInfo.pacing || '';
    if (rtInfo.pacing === 'simulated') {
      pacingEl.textContent = `simulated · real-time factor ${fmt(rtInfo.realtime_factor, 3)} · behind wall clock ${fmt(rtInfo.behind_wall_clock_s, 3)} s · late ticks ${rtInfo.late_ticks ?? '-'}`;
    } else {
      pacingEl.textContent = rtInfo.pacing ? `${rtInfo.pacing} (hardware deadline)${rtInfo.late_ticks !== undefined ? ` · late ticks ${rtInfo.late_ticks}` : ''}` : '-';
    }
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
      // clear_fault also acknowledges an alarm (a fallback latches no fault)
      $('cmd-clear').disabled = !(s.lifecycle === 'fault' || faults.length || s.alarm);
    }
    this.app.emit('rig', s, meta);
  }
}
