// With --auth: a viewer token sees the dashboard with every operator control disabled, and a POST forced
// past the disabled buttons is 403 (problem+json); no token is 401; an operator token entered in the token
// field turns the controls on. The viewer's WebSocket receives live telemetry.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startDaemon, launchBrowser, openDashboard, unexpectedErrors, shot, rest } from './lib/harness.mjs';

let daemon, browser, viewer, operator;
before(async () => {
  daemon = await startDaemon({ auth: true });
  viewer = await daemon.token('viewer');
  operator = await daemon.token('operator');
  browser = await launchBrowser();
});
after(async () => {
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

const OPERATOR_BUTTONS = ['#cmd-levitate', '#cmd-stop', '#cmd-clear', '#cmd-speed', '#runup-start', '#frf-start', '#design-start', '#ctl-activate', '#model-create'];

test('a viewer token: operator controls disabled, forced POSTs are 403 problem+json', { timeout: 60000 }, async () => {
  const { page, context, errors } = await openDashboard(browser, daemon, { token: viewer });
  assert.match(await page.textContent('#role'), /viewer/);
  for (const sel of OPERATOR_BUTTONS) assert.equal(await page.isDisabled(sel), true, `${sel} is enabled for a viewer`);
  assert.equal(await page.isDisabled('#speed-input'), true);
  const forced = await page.evaluate(async (token) => {
    const post = async (route, body) => {
      const r = await fetch(route, { method: 'POST', headers: { Authorization: `Bearer ${token}`, 'Content-Type': 'application/json' }, body: JSON.stringify(body) });
      return { status: r.status, type: r.headers.get('content-type'), body: await r.text() };
    };
    return {
      command: await post('/api/v1/rig/commands', { command: 'levitate' }),
      run: await post('/api/v1/runs', { kind: 'design-pid', params: {} }),
    };
  }, viewer);
  console.log(`viewer forced POSTs: ${JSON.stringify(forced)}`);
  for (const [what, r] of Object.entries(forced)) {
    assert.equal(r.status, 403, `viewer POST (${what}) answered ${r.status}: ${r.body}`);
    assert.match(r.type || '', /application\/problem\+json/, `viewer POST (${what}) is not problem+json`);
    const p = JSON.parse(r.body);
    assert.equal(p.status, 403);
  }
  // reads work for a viewer
  assert.equal((await rest(daemon, 'GET', '/api/v1/rig', { token: viewer })).status, 200);
  await shot(page, 'viewer-rig');
  // the two forced POSTs make Chromium log their 403s; nothing else may be on the console
  assert.deepEqual(unexpectedErrors(errors, [403]), []);
  await context.close();
});

test('no token: 401 on the API, shown on the status bar; health stays open', { timeout: 60000 }, async () => {
  const r = await rest(daemon, 'GET', '/api/v1/whoami');
  assert.equal(r.status, 401, `whoami without a token: ${r.status} ${r.text}`);
  assert.equal((await rest(daemon, 'GET', '/api/v1/health')).status, 200);
  const { page, context, errors } = await openDashboard(browser, daemon);
  assert.match(await page.textContent('#role'), /none/);
  assert.equal(await page.getAttribute('#statusbar', 'data-level'), 'error');
  assert.match(await page.textContent('#status-text'), /401/);
  for (const sel of OPERATOR_BUTTONS) assert.equal(await page.isDisabled(sel), true, `${sel} is enabled without a token`);
  // an operator token typed in the token field turns the controls on
  await page.fill('#token-input', operator);
  await page.click('#token-save');
  await page.waitForFunction(() => document.getElementById('role').dataset.role === 'operator', null, { timeout: 10000 });
  assert.equal(await page.isDisabled('#cmd-levitate'), false);
  assert.equal(await page.evaluate(() => sessionStorage.getItem('amb.token')), operator, 'token kept in sessionStorage');
  await shot(page, 'operator-token-entered');
  // 401s of the page before the token was entered are expected here
  assert.deepEqual(unexpectedErrors(errors, [401]).filter((e) => !/WebSocket/.test(e.text)), []);
  await context.close();
});

test('the viewer\'s WebSocket receives live telemetry', { timeout: 60000 }, async () => {
  const lev = await rest(daemon, 'POST', '/api/v1/rig/commands', { body: { command: 'levitate' }, token: operator });
  assert.equal(lev.status, 200, `operator levitate: ${lev.status} ${lev.text}`);
  const { page, context, errors } = await openDashboard(browser, daemon, { token: viewer });
  await page.waitForFunction(() => document.getElementById('conn').dataset.state === 'open', null, { timeout: 10000 })
    .catch(() => { throw new Error('the WebSocket did not open with a viewer token: the dashboard sends it as ?access_token= (browsers cannot set Authorization on a WebSocket); docs/API.md does not say how a browser authenticates the stream'); });
  const a = await page.evaluate(() => window.__amb.orbitPointCount());
  await page.waitForTimeout(2000);
  const b = await page.evaluate(() => window.__amb.orbitPointCount());
  assert.ok(b > a, `no telemetry for the viewer: ${a} -> ${b}`);
  assert.deepEqual(unexpectedErrors(errors), []);
  await context.close();
});
