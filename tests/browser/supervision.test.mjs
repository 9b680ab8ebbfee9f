// Supervision on the dashboard, against the live simulated rig of a real ambd (trial window on, default):
// Stop from the page ramps the speed down (stop state "ramp" shown, speed falling) and sets the rotor down at
// rest; Emergency stop sets it down at once; a deliberately weak PID (kp 0.1 x the safe PID's, unstable on
// the rig) activated with an override at 3,000 rpm falls back to the safe PID, and the alarm banner and the
// event log say so until the fault is cleared from the banner; the event log pages older events.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startDaemon, launchBrowser, openDashboard, unexpectedErrors, shot, showTab, rest } from './lib/harness.mjs';

let daemon, browser, page, context, errors;
before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  ({ page, context, errors } = await openDashboard(browser, daemon, { hash: '#rig' }));
});
after(async () => {
  if (context) await context.close();
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

const lifecycle = () => page.getAttribute('#rig-lifecycle', 'data-lifecycle');
const shownSpeed = async () => Number(await page.textContent('#rig-speed'));

async function levitateFromPage() {
  await showTab(page, 'rig');
  await page.waitForSelector('#cmd-levitate:not([disabled])');
  await page.click('#cmd-levitate');
  await page.waitForFunction(() => document.getElementById('rig-lifecycle').dataset.lifecycle === 'levitated', null, { timeout: 20000 })
    .catch(async () => { throw new Error(`rig did not levitate: ${await lifecycle()}, faults ${await page.textContent('#rig-faults')}`); });
}

async function spinFromPage(rpm) {
  await page.fill('#speed-input', String(rpm));
  await page.click('#cmd-speed');
  await page.waitForFunction((r) => Number(document.getElementById('rig-speed').textContent) >= 0.95 * r, rpm, { timeout: 30000 })
    .catch(async () => { throw new Error(`rig did not reach ${rpm} rpm: shows ${await page.textContent('#rig-speed')} rpm, ${await lifecycle()}`); });
}

test('Stop from the page ramps the speed down and sets the rotor down at rest', { timeout: 90000 }, async () => {
  await levitateFromPage();
  // 3,000 rpm: a 3 s ramp at the default 1,000 rpm/s, so that a page on a loaded host (which showed the
  // ramp ~0.7 s late at 1,000 rpm, and once only after set-down) still sees it while it runs.
  await spinFromPage(3000);
  const start = await shownSpeed();
  await page.click('#cmd-stop');
  // What the page shows at the moment it shows the ramp, read in that same evaluation: a ramp of a few
  // seconds can end between two separate reads on a loaded host (CI: 'ramp' seen, then 'none' read).
  const seen = await (await page.waitForFunction(() => {
    const st = document.getElementById('rig-stop');
    if (st.dataset.stop !== 'ramp') return null;
    return { text: st.textContent, speed: Number(document.getElementById('rig-speed').textContent),
      life: document.getElementById('rig-lifecycle').dataset.lifecycle };
  }, null, { timeout: 3000 })).jsonValue();
  const rampText = seen.text;
  const s1 = seen.speed;
  const life1 = seen.life;
  await shot(page, 'rig-stop-ramp');
  await page.waitForTimeout(300);
  const s2 = await shownSpeed();
  console.log(`stop from ${start} rpm: "${rampText}", ${s1} -> ${s2} rpm 300 ms later (${life1})`);
  assert.match(rampText, /ramp/);
  // a ramp, not a drop: still levitated while it slows, and the speed falls
  assert.equal(life1, 'levitated', 'the rotor stays levitated while the speed ramps down');
  assert.ok(s2 < s1 || s2 < 60, `speed not falling: ${s1} -> ${s2} rpm`);
  await page.waitForFunction(() => document.getElementById('rig-lifecycle').dataset.lifecycle === 'configured', null, { timeout: 10000 });
  const end = await page.evaluate(() => ({ speed: Number(document.getElementById('rig-speed').textContent), faults: document.getElementById('rig-faults').textContent,
    stop: document.getElementById('rig-stop').textContent }));
  console.log(`after the ramp: ${JSON.stringify(end)}`);
  assert.ok(end.speed < 60, `set down at ${end.speed} rpm, not at rest`);
  assert.equal(end.faults.trim(), 'none');
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('Emergency stop from the page sets the rotor down within 2 s', { timeout: 90000 }, async () => {
  await levitateFromPage();
  await spinFromPage(1000);
  const cls = await page.getAttribute('#cmd-estop', 'class');
  assert.match(cls, /estop/, 'the emergency stop is styled apart from Stop');
  const t0 = Date.now();
  await page.click('#cmd-estop');
  await page.waitForFunction(() => document.getElementById('rig-lifecycle').dataset.lifecycle === 'configured', null, { timeout: 2000 })
    .catch(async () => { throw new Error(`not set down within 2 s: ${await lifecycle()}, stop ${await page.textContent('#rig-stop')}`); });
  const ms = Date.now() - t0;
  await page.waitForFunction(() => document.getElementById('rig-stop').dataset.stop === 'emergency', null, { timeout: 3000 });
  const stopText = await page.textContent('#rig-stop');
  console.log(`emergency stop: configured after ${ms} ms; stop "${stopText}"; speed ${await page.textContent('#rig-speed')} rpm`);
  await shot(page, 'rig-emergency-stop');
  const r = await rest(daemon, 'GET', '/api/v1/rig');
  assert.equal(r.data.stop, 'emergency');
  assert.equal(r.data.levitate_command, false);
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('a weak PID activated with an override at 3000 rpm falls back: alarm banner, event log, clear fault', { timeout: 120000 }, async () => {
  await levitateFromPage();
  await spinFromPage(3000);
  // the safe PID the rig starts with, and a copy with kp x 0.1 (unstable on the rig)
  const rig = (await rest(daemon, 'GET', '/api/v1/rig')).data;
  const safeId = rig.active_controller.id;
  const safe = (await rest(daemon, 'GET', `/api/v1/controllers/${safeId}`)).data;
  const file = { ...safe.file, name: 'weak PID (kp x 0.1)' };
  delete file.checks;
  file.pid = file.pid.map((p) => ({ ...p, kp: p.kp * 0.1 }));
  const up = await rest(daemon, 'POST', '/api/v1/controllers', { body: file });
  assert.equal(up.status, 201, up.text);
  const weakId = up.data.id;
  const act = await rest(daemon, 'POST', `/api/v1/controllers/${weakId}/activate`, { body: { override: { reason: 'browser test: deliberately weak PID, expect a fallback' } } });
  console.log(`activation of weak PID #${weakId} (kp ${file.pid[0].kp}) with override: ${act.status} ${act.data && (act.data.activation_check ? act.data.activation_check.decision : act.data.reason)}`);
  assert.equal(act.status, 200, `the override was not accepted: ${act.text.slice(0, 400)}`);
  assert.equal(act.data.activation_check.decision, 'accepted_with_override');

  await page.waitForSelector('#alarm-banner:not([hidden])', { timeout: 20000 }).catch(async () => {
    throw new Error(`no alarm banner; rig: ${JSON.stringify((await rest(daemon, 'GET', '/api/v1/rig')).data).slice(0, 600)}`);
  });
  const banner = await page.evaluate(() => ({ kind: document.getElementById('alarm-banner').dataset.kind, text: document.getElementById('alarm-banner').textContent }));
  console.log(`banner: ${banner.text.replace(/\s+/g, ' ').trim()}`);
  assert.equal(banner.kind, 'fallback');
  assert.match(banner.text, /fallback/i);
  assert.match(banner.text, /weak PID/, 'the banner names the controller that fell back');
  assert.match(banner.text, /rpm/, 'the banner gives the speed');
  // the loop fell back before any touchdown: still levitated, on the safe PID
  await page.waitForFunction((id) => document.getElementById('rig-controller').textContent.includes(`#${id})`), safeId, { timeout: 5000 });
  assert.equal(await lifecycle(), 'levitated');

  const row = page.locator('#events-table tbody tr[data-kind="fallback"]').first();
  await row.waitFor({ timeout: 5000 });
  const rowText = await row.textContent();
  console.log(`event log row: ${rowText}`);
  assert.equal(await row.getAttribute('data-severity'), 'alarm');
  assert.match(rowText, /fallback/);
  // newest first: the fallback is above the override and the swap that led to it
  const kinds = await page.$$eval('#events-table tbody tr', (trs) => trs.map((tr) => tr.dataset.kind));
  assert.ok(kinds.indexOf('fallback') < kinds.indexOf('override'), `order: ${kinds.join(',')}`);
  // the severity filter keeps the alarm and drops the info rows
  await page.selectOption('#events-severity', 'alarm');
  await page.waitForFunction(() => [...document.querySelectorAll('#events-table tbody tr')].every((tr) => tr.dataset.severity === 'alarm'), null, { timeout: 5000 });
  assert.ok(await page.locator('#events-table tbody tr[data-kind="fallback"]').count() >= 1);
  await shot(page, 'rig-fallback-alarm');
  await page.selectOption('#events-severity', '');

  await page.click('#alarm-clear');
  await page.waitForSelector('#alarm-banner', { state: 'hidden', timeout: 5000 });
  const after = (await rest(daemon, 'GET', '/api/v1/rig')).data;
  assert.equal(after.alarm, null);
  await page.waitForTimeout(1500);  // a poll or two later the banner stays away
  assert.equal(await page.isHidden('#alarm-banner'), true);
  await shot(page, 'rig-fallback-cleared');
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('the event log pages older events', { timeout: 60000 }, async () => {
  for (let i = 0; i < 60; i++) {
    const r = await rest(daemon, 'POST', '/api/v1/rig/commands', { body: { command: 'speed', speed_rpm: 0 } });
    assert.equal(r.status, 200);
  }
  await page.selectOption('#events-severity', '');
  await page.click('#events-refresh');
  await page.waitForSelector('#events-more:not([hidden])', { timeout: 5000 });
  const n1 = Number(await page.getAttribute('#events-table', 'data-count'));
  await page.click('#events-more');
  await page.waitForFunction((n) => Number(document.getElementById('events-table').dataset.count) > n, n1, { timeout: 5000 });
  const n2 = Number(await page.getAttribute('#events-table', 'data-count'));
  const total = (await rest(daemon, 'GET', '/api/v1/events?limit=500')).data.items.length;
  console.log(`event log: ${n1} rows, ${n2} after "Older events" (daemon holds ${total})`);
  assert.equal(n1, 50);
  assert.ok(n2 > 50 && n2 <= total);
  assert.deepEqual(unexpectedErrors(errors), []);
});
