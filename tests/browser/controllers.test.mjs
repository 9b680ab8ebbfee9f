// Controller design from the form (PID + LQG2 with the Table 2 weights; a PID with kp = -20000), the checks
// and Hankel singular values, and activation: a stable controller activates after the confirmation; the
// unstable one is refused with a 409 problem whose reason and poles the page shows.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startDaemon, launchBrowser, openDashboard, unexpectedErrors, shot, showTab, waitRunDone } from './lib/harness.mjs';

let daemon, browser, page, context, errors;
before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  ({ page, context, errors } = await openDashboard(browser, daemon, { hash: '#controllers' }));
});
after(async () => {
  if (context) await context.close();
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

async function designFromForm(kind, fields = {}) {
  await showTab(page, 'controllers');
  await page.selectOption('#design-kind', kind);
  for (const [k, v] of Object.entries(fields)) await page.fill(`#design-form [name=${k}]`, String(v));
  const before = await page.getAttribute('#controller-detail', 'data-controller-id');
  const n = await page.evaluate(() => window.__amb.problems().length);
  await page.click('#design-start');
  await waitRunDone(page, '#design-progress', { kind, problemsBefore: n, timeoutMs: 120000 });
  await page.waitForFunction((b) => {
    const id = document.getElementById('controller-detail').dataset.controllerId;
    return id && id !== b;
  }, before, { timeout: 20000 });
  return page.getAttribute('#controller-detail', 'data-controller-id');
}

async function activate() {
  await page.click('#ctl-activate');
  await page.waitForSelector('#confirm-dialog[open]');
  await page.click('#confirm-ok');
}

test('PID + LQG2 design: checks and Hankel singular values; activation after confirmation', { timeout: 180000 }, async () => {
  const id = await designFromForm('design-lqg');
  const r = await page.evaluate(() => ({ stable: document.getElementById('ctl-checks').dataset.stable,
    hsv: Number(document.getElementById('hsv-plot').dataset.points), text: document.getElementById('ctl-checks').textContent }));
  console.log(`LQG2 controller #${id}: stable=${r.stable}, ${r.hsv} HSV; ${r.text.slice(0, 160)}`);
  assert.equal(r.stable, 'true');
  assert.ok(r.hsv >= 6, `Hankel singular values shown: ${r.hsv}`);
  assert.match(r.text, /zone/);
  await shot(page, 'controllers-lqg2-checks');
  await activate();
  await page.waitForSelector('#ctl-activated:not([hidden])', { timeout: 20000 }).catch(async () => {
    throw new Error(`activation of the stable LQG2 controller failed: ${await page.textContent('#ctl-refusal')} / ${await page.textContent('#status-text')}`);
  });
  await showTab(page, 'rig');
  await page.waitForFunction((cid) => document.getElementById('rig-controller').textContent.includes(`#${cid}`), id, { timeout: 10000 });
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('activating an unstable PID (kp = -20000) shows the refusal', { timeout: 180000 }, async () => {
  const id = await designFromForm('design-pid', { kp: -20000 });
  assert.equal(await page.getAttribute('#ctl-checks', 'data-stable'), 'false', 'the checks show the loop unstable');
  await activate();
  await page.waitForSelector('#ctl-refusal:not([hidden])', { timeout: 20000 });
  const r = await page.evaluate(() => ({ status: document.getElementById('ctl-refusal').dataset.status,
    text: document.getElementById('ctl-refusal').textContent, bar: document.getElementById('status-text').textContent,
    level: document.getElementById('statusbar').dataset.level }));
  console.log(`refusal of controller #${id}: ${r.text}`);
  assert.equal(r.status, '409');
  assert.match(r.text, /refused/i);
  assert.match(r.text, /poles: /, 'the refusal lists the poles');
  assert.match(r.text, /\|z\| = 1\.0/, 'the refusal gives the max pole modulus > 1');
  assert.equal(r.level, 'error');
  assert.match(r.bar, /409/);
  await shot(page, 'controllers-refusal');
  // the rig kept the controller it had
  await showTab(page, 'rig');
  const ctl = await page.textContent('#rig-controller');
  assert.ok(!ctl.includes(`#${id})`), `the rig took the refused controller: ${ctl}`);
  assert.deepEqual(unexpectedErrors(errors, [409]), []);
});
