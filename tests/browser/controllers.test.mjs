// Controller design from the form (PID + LQG2 with the Table 2 weights; a PID with kp = -20000), the checks
// and Hankel singular values, and activation, judged by the daemon on the running rig: a stable controller
// activates after the confirmation -- through the override flow when the daemon asks for one (zone C on the
// rig), whose per-channel table names the channels "AMB 1 x" ...; the unstable one is refused with a 409
// problem whose reason and poles the page shows, and its checks show "unstable", never a zone badge.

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

test('PID + LQG2 design: checks and Hankel singular values; activation after confirmation (override when asked)', { timeout: 180000 }, async () => {
  const id = await designFromForm('design-lqg');
  const r = await page.evaluate(() => ({ stable: document.getElementById('ctl-checks').dataset.stable,
    hsv: Number(document.getElementById('hsv-plot').dataset.points), text: document.getElementById('ctl-checks').textContent }));
  console.log(`LQG2 controller #${id}: stable=${r.stable}, ${r.hsv} HSV; ${r.text.slice(0, 160)}`);
  assert.equal(r.stable, 'true');
  assert.ok(r.hsv >= 6, `Hankel singular values shown: ${r.hsv}`);
  assert.match(r.text, /zone/);
  assert.match(r.text, /designed-for plant/, 'the zone says which plant it was computed on');
  // the design's margin and sensitivity tables name the channels, not 0, 1: the designed-for plant is one
  // plane (sensors [AMB 1, AMB 2], x and y alike), so two rows each
  const names = await page.evaluate(() => [...document.querySelectorAll('#ctl-checks td.channel-name')].map((td) => td.textContent));
  console.log(`design check channels: ${names.join(', ')}`);
  assert.deepEqual(names, ['AMB 1', 'AMB 2', 'AMB 1', 'AMB 2'], 'margins and sensitivity rows per AMB of the plane');
  assert.match(r.text, /one plane: x and y alike/);
  await shot(page, 'controllers-lqg2-checks');
  await activate();
  await page.waitForSelector('#ctl-activated:not([hidden]), #ctl-refusal:not([hidden])', { timeout: 30000 });
  let overridden = false;
  if (await page.isVisible('#ctl-refusal')) {
    const ref = await page.evaluate(() => {
      const box = document.getElementById('ctl-refusal');
      return { text: box.textContent, decision: box.dataset.decision, reason: box.dataset.reason,
        channels: [...box.querySelectorAll('td.channel-name')].map((td) => td.textContent), offer: !!document.getElementById('ctl-override') };
    });
    console.log(`LQG2 activation answered ${ref.decision} (${ref.reason}); channels ${ref.channels.join(', ')}`);
    if (!ref.offer) throw new Error(`activation of the stable LQG2 controller refused without an override offer: ${ref.text}`);
    assert.match(ref.text, /AMB 1 x/, 'the refusal names the channels');
    assert.deepEqual(ref.channels.slice().sort(), ['AMB 1 x', 'AMB 1 y', 'AMB 2 x', 'AMB 2 y']);
    await shot(page, 'controllers-lqg2-needs-override');
    // the reason is required: a too-short one does not close the dialog
    await page.click('#ctl-override');
    await page.waitForSelector('#override-dialog[open]');
    await page.fill('#override-reason', 'ok');
    await page.click('#override-ok');
    assert.equal(await page.isVisible('#override-dialog'), true, 'a 2-character reason was accepted');
    await page.fill('#override-reason', 'browser test: zone C accepted for the LQG2 check');
    await page.click('#override-ok');
    overridden = true;
  }
  await page.waitForSelector('#ctl-activated:not([hidden])', { timeout: 30000 }).catch(async () => {
    throw new Error(`activation of the stable LQG2 controller failed: ${await page.textContent('#ctl-refusal')} / ${await page.textContent('#status-text')}`);
  });
  const ok = await page.evaluate(() => ({ text: document.getElementById('ctl-activated').textContent, decision: document.getElementById('ctl-activated').dataset.decision }));
  console.log(`LQG2 activated (${ok.decision}): ${ok.text.slice(0, 200)}`);
  if (overridden) assert.equal(ok.decision, 'accepted_with_override');
  assert.match(ok.text, /AMB 1 x/, 'the accepted check lists the channels');
  await shot(page, 'controllers-lqg2-activated');
  await showTab(page, 'rig');
  await page.waitForFunction((cid) => document.getElementById('rig-controller').textContent.includes(`#${cid}`), id, { timeout: 10000 });
  assert.deepEqual(unexpectedErrors(errors, overridden ? [409] : []), []);
});

test('activating an unstable PID (kp = -20000) shows the refusal', { timeout: 180000 }, async () => {
  const id = await designFromForm('design-pid', { kp: -20000 });
  assert.equal(await page.getAttribute('#ctl-checks', 'data-stable'), 'false', 'the checks show the loop unstable');
  const badges = await page.$$eval('#ctl-checks .zone', (z) => z.map((b) => b.textContent));
  assert.ok(badges.length > 0 && badges.every((b) => b === 'unstable'), `zone badges on an unstable loop: ${badges.join(', ')}`);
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
