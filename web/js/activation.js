// What an activation answered, shown where the operator asked for it, and the override flow.
//
// POST /api/v1/controllers/{id}/activate is judged on the running rig profile (not the plant the controller
// was designed for): 200 carries `activation_check` (decision, per-channel zones and margins named
// "AMB 1 x" ...), 409 a problem with `reason`, `decision`, `overridable` and `checks`. The page never
// guesses whether an override would help: `overridable` says it does; for `decision: "refused"` the page
// still offers the override, re-posts with the operator's reason, and shows whatever the daemon answers
// (while its trial window is on it accepts, and the loop falls back on orbit growth).
//
// A zone badge is only meaningful for a stable loop: zoneBadge() prints "unstable" instead whenever the
// checks it comes from say the loop is unstable (stable false, or a pole modulus >= 1), so no "zone A" ever
// sits next to an unstable loop.

import { fmt, el } from './api.js';
import { channelName } from './plots.js';

const $ = (id) => document.getElementById(id);

export const REASON_TEXT = {
  unstable: 'the closed loop is unstable on the running rig',
  iso14839_zone_D: 'a sensitivity peak is in ISO 14839-3 zone D',
  delay_margin: "a delay margin is below the loop's own p99.9 latency + compute time",
  iso14839_zone_C: 'a sensitivity peak is in ISO 14839-3 zone C (override needed)',
  delay_margin_floor: 'a delay margin is below the configured floor (override needed)',
  loop_not_accepting: 'the loop is in fault: the controller stays offered and takes over once the fault is cleared',
  check_failed: 'the check itself failed',
};

function maxModulus(checks) {
  if (!checks) return undefined;
  if (typeof checks.max_pole_modulus === 'number') return checks.max_pole_modulus;
  const st = checks.stability;
  if (st && typeof st === 'object') return st.max_modulus ?? st.max_pole_modulus;
  return undefined;
}

/** True when the checks say the loop is unstable (stable false, or a pole on or outside the unit circle). */
export function isUnstable(checks) {
  if (!checks || typeof checks !== 'object') return false;
  if (checks.stable === false) return true;
  if (checks.stability && checks.stability.stable === false) return true;
  const m = maxModulus(checks);
  return typeof m === 'number' && m >= 1;
}

/** The zone badge, or "unstable" when the loop the zone was computed for is unstable. */
export function zoneBadge(zone, { unstable = false, title } = {}) {
  if (unstable) return el('span', { class: 'zone', dataset: { zone: 'unstable' }, text: 'unstable', title: title || 'the closed loop is unstable: no ISO 14839-3 zone applies' });
  return el('span', { class: 'zone', dataset: { zone: zone || '' }, text: zone || '?', title });
}

export function poleText(p) {
  if (Array.isArray(p)) return `${fmt(p[0], 4)}${p[1] >= 0 ? '+' : '−'}${fmt(Math.abs(p[1]), 4)}j`;
  if (p && typeof p === 'object') return `${fmt(p.re, 4)}${p.im >= 0 ? '+' : '−'}${fmt(Math.abs(p.im), 4)}j`;
  return String(p);
}

const ms = (s) => (typeof s === 'number' ? fmt(s * 1000, 3) : '-');

/** Per-channel table (AMB 1 x ...): zone, sensitivity peak, delay margin, phase and gain margins. */
export function channelTable(channels, { unstable = false } = {}) {
  return el('table', { class: 'compact channels' },
    el('thead', {}, el('tr', {}, ...['channel', 'zone', 'sensitivity peak', 'at Hz', 'delay margin ms', 'phase margin °', 'gain margin', 'at rpm']
      .map((t) => el('th', { text: t })))),
    el('tbody', {}, ...channels.map((c, i) => el('tr', { dataset: { channel: c.name ?? String(i) } },
      el('td', { class: 'channel-name', text: c.name ?? channelName(i) }),
      el('td', {}, zoneBadge(c.zone, { unstable })),
      el('td', { class: 'num', text: fmt(c.sensitivity_peak, 3) }),
      el('td', { class: 'num', text: fmt(c.sensitivity_freq_hz, 4) }),
      el('td', { class: 'num', text: ms(c.delay_margin_s) }),
      el('td', { class: 'num', text: fmt(c.phase_margin_deg, 3) }),
      el('td', { class: 'num', text: fmt(c.gain_margin, 3) }),
      el('td', { class: 'num', text: fmt(c.at_speed_rpm, 4) })))));
}

function profileLine(profile) {
  if (!profile) return null;
  return el('div', { class: 'small muted', text: `judged on the running rig: profile ${profile.name || '?'} (${profile.source || '?'})` });
}

function speedsLine(speeds) {
  if (!Array.isArray(speeds) || !speeds.length) return null;
  const bad = speeds.filter((s) => !s.stable);
  const range = `${fmt(speeds[0].speed_rpm, 4)}…${fmt(speeds[speeds.length - 1].speed_rpm, 5)} rpm (${speeds.length} speeds)`;
  if (!bad.length) return el('div', { class: 'small', text: `stable at every speed checked, ${range}` });
  return el('div', { class: 'small check-bad', text: `unstable at ${bad.map((s) => `${fmt(s.speed_rpm, 5)} rpm (|z| ${fmt(s.max_pole_modulus, 6)})`).slice(0, 8).join(', ')}${bad.length > 8 ? ' …' : ''} of ${range}` });
}

/** The 200 answer: decision, the running rig's per-channel zones and margins. */
export function acceptedBox(c, data) {
  const chk = (data && data.activation_check) || {};
  const unstable = isUnstable(chk);
  const override = chk.decision === 'accepted_with_override';
  const box = $('ctl-activated');
  box.className = override ? 'ok-box override' : 'ok-box';
  box.dataset.decision = chk.decision || '';
  box.replaceChildren(
    el('h4', { text: `Controller #${c.id} is active${override ? ' (accepted with override)' : ''}` }),
    el('div', { text: `rig: ${data && data.lifecycle} · active ${data && data.active_controller ? `${data.active_controller.name} (#${data.active_controller.id})` : '?'}` }),
    chk.decision ? el('div', {}, `decision ${chk.decision}`, chk.reason ? ` · ${chk.reason}` : '',
      chk.iso14839_zone || unstable ? ' · zone on the running rig ' : '', chk.iso14839_zone || unstable ? zoneBadge(chk.iso14839_zone, { unstable }) : '') : null,
    chk.detail ? el('div', { class: 'muted', text: chk.detail }) : null,
    chk.override && chk.override.reason ? el('div', { text: `override reason: ${chk.override.reason}` }) : null,
    profileLine(chk.profile),
    data && data.trial && data.trial.active ? el('div', { class: 'small', text: `trial window: ${fmt(data.trial.remaining_s, 3)} s, falls back to #${data.trial.previous_controller_id} on orbit growth` }) : null,
    speedsLine(chk.speeds),
    Array.isArray(chk.channels) && chk.channels.length ? channelTable(chk.channels, { unstable }) : null);
  box.hidden = false;
}

/** The 409 (or other error) answer, with an Override… button when an override may help. */
export function refusalBox(e, { onOverride, afterOverride = false } = {}) {
  const p = e.problem || {};
  const checks = p.checks || {};
  const poles = checks.poles || checks.unstable_poles || [];
  const unstable = isUnstable(checks);
  const needsOverride = p.decision === 'needs_override';
  const offer = !!onOverride && (p.overridable === true || p.decision === 'refused');
  const box = $('ctl-refusal');
  const title = needsOverride ? 'Activation needs an operator override' : 'Activation refused';
  box.replaceChildren(
    el('h4', { text: `${title} (${e.status || 'network'}${p.title ? ` ${p.title}` : ''})${afterOverride ? ' — even with the override' : ''}` }),
    el('div', { class: 'reason' }, el('code', { text: p.reason || 'no reason given' }), REASON_TEXT[p.reason] ? ` — ${REASON_TEXT[p.reason]}` : ''),
    p.detail ? el('div', { class: 'detail', text: p.detail }) : null,
    p.decision ? el('div', { class: 'small', text: `decision: ${p.decision}${p.overridable !== undefined ? ` · overridable: ${p.overridable}` : ''}` }) : null,
    checks.max_pole_modulus !== undefined ? el('div', { text: `max closed-loop pole |z| = ${fmt(checks.max_pole_modulus, 6)}${typeof checks.unstable_at_rpm === 'number' ? ` · unstable at ${fmt(checks.unstable_at_rpm, 5)} rpm` : ''}` }) : null,
    poles.length ? el('div', { class: 'poles', text: `poles: ${poles.slice(0, 12).map(poleText).join(', ')}${poles.length > 12 ? ` … (${poles.length})` : ''}` }) : null,
    checks.iso14839_zone || unstable ? el('div', {}, 'ISO 14839-3 zone on the running rig ', zoneBadge(checks.iso14839_zone, { unstable })) : null,
    typeof checks.min_delay_margin_s === 'number' ? el('div', { class: 'small', text: `min delay margin ${ms(checks.min_delay_margin_s)} ms (required ${ms(checks.required_delay_margin_s)} ms)` }) : null,
    profileLine(checks.profile),
    speedsLine(checks.speeds),
    Array.isArray(checks.zones) && checks.zones.length ? channelTable(checks.zones, { unstable }) : null,
    offer ? el('div', { class: 'override-offer' },
      el('button', { id: 'ctl-override', class: 'override-btn', onclick: () => onOverride(p) }, 'Override…'),
      el('span', { class: 'small muted', text: p.overridable ? ' an override with a reason is accepted and logged'
        : ' refused: an override may still be accepted while the trial window is on (the daemon decides)' })) : null);
  box.dataset.status = String(e.status);
  box.dataset.reason = p.reason || '';
  box.dataset.decision = p.decision || '';
  box.hidden = false;
}

/** Asks for the override reason (required, at least 3 characters); resolves to it, or null on cancel. */
export function askOverrideReason(c, problem) {
  const dlg = $('override-dialog');
  const input = $('override-reason');
  $('override-text').textContent = `Activate #${c.id} "${c.name}" with an operator override? The daemon said: ${problem.reason || '?'}` +
    `${problem.detail ? ` (${problem.detail})` : ''}. The override and its reason are logged; after the swap the trial window falls back to the previous controller on orbit growth.`;
  input.value = '';
  const check = () => input.setCustomValidity(input.value.trim().length >= 3 ? '' : 'give a reason of at least 3 characters');
  input.oninput = check;
  check();
  return new Promise((resolve) => {
    dlg.addEventListener('close', () => {
      const reason = input.value.trim();
      resolve(dlg.returnValue === 'ok' && reason.length >= 3 ? reason : null);
    }, { once: true });
    dlg.returnValue = '';
    dlg.showModal();
    input.focus();
  });
}
