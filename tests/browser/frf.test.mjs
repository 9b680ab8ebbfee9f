// A short FRF campaign started from the form shows the 4x4 Bode matrix (paper Fig. 5) with the measured and
// nominal-model curves; a validation run started from its button adds the validated-model curve (Fig. 7).
// The Campbell diagram (Fig. 9) of a paper-rig model is drawn with its critical speeds.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startDaemon, launchBrowser, openDashboard, unexpectedErrors, shot, showTab, waitRunDone, openapiMentions } from './lib/harness.mjs';

let daemon, browser, page, context, errors;
before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  ({ page, context, errors } = await openDashboard(browser, daemon, { hash: '#frf' }));
});
after(async () => {
  if (context) await context.close();
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

const bodeState = () => page.evaluate(() => {
  const b = document.getElementById('bode');
  const u = window.__amb.app.frf;
  return { cells: Number(b.dataset.cells), curves: b.dataset.curves, points: Number(b.dataset.points || 0), frf: b.dataset.frfRunId, validation: u.validation && u.validation.id };
});

test('an FRF campaign from the form shows the Bode matrix (measured + nominal)', { timeout: 360000 }, async () => {
  await showTab(page, 'frf');
  const f = '#frf-form';
  await page.fill(`${f} [name=count]`, '16');
  await page.fill(`${f} [name=start_hz]`, '5');
  await page.fill(`${f} [name=stop_hz]`, '400');
  await page.fill(`${f} [name=record_samples]`, '2000');
  await page.fill(`${f} [name=discard_samples]`, '500');
  await page.fill(`${f} [name=pause_samples]`, '500');
  const n = await page.evaluate(() => window.__amb.problems().length);
  await page.click('#frf-start');
  try {
    await waitRunDone(page, '#frf-progress', { kind: 'frf', problemsBefore: n, timeoutMs: 300000 });
  } catch (e) {
    throw new Error(`${e.message}${(await openapiMentions(daemon, 'frf')) ? '' : ' (GET /api/v1/openapi.json does not mention "frf" either)'}`);
  }
  await page.waitForFunction(() => Number(document.getElementById('bode').dataset.cells) === 16, null, { timeout: 20000 });
  const hdrs = await page.evaluate(() => [...document.querySelectorAll('#bode .hdr')].map((h) => h.textContent));
  assert.deepEqual(hdrs, ['input AMB 1 x', 'input AMB 1 y', 'input AMB 2 x', 'input AMB 2 y',
    'output AMB 1 x', 'output AMB 1 y', 'output AMB 2 x', 'output AMB 2 y'], `FRF matrix headers: ${hdrs}`);
  const s = await bodeState();
  console.log(`FRF run #${s.frf}: ${s.cells} cells, ${s.points} frequencies, curves ${s.curves}`);
  assert.equal(s.points, 16);
  assert.ok(s.curves.split(',').includes('measured'), `curves: ${s.curves}`);
  assert.ok(s.curves.split(',').includes('nominal'), `no nominal-model curve (docs/API.md: result.model.nominal): ${s.curves}`);
  const logAxes = await page.evaluate(() => {
    const cell = document.querySelector('#bode .cell');
    return cell.querySelector('canvas') !== null;
  });
  assert.ok(logAxes, 'Bode cells have no canvas');
  await shot(page, 'frf-bode-magnitude');
  await page.check('input[name=bode-part][value=phase]');
  await page.waitForTimeout(300);
  await shot(page, 'frf-bode-phase');
  await page.check('input[name=bode-part][value=mag]');
});

test('validation from its button overlays the validated model', { timeout: 360000 }, async () => {
  await showTab(page, 'frf');
  await page.waitForSelector('#validate-start:not([disabled])', { timeout: 10000 });
  const n = await page.evaluate(() => window.__amb.problems().length);
  await page.click('#validate-start');
  try {
    await waitRunDone(page, '#val-progress', { kind: 'validation', problemsBefore: n, timeoutMs: 300000 });
  } catch (e) {
    throw new Error(`${e.message}${(await openapiMentions(daemon, 'validation')) ? '' : ' (GET /api/v1/openapi.json does not mention "validation" either)'}`);
  }
  await page.waitForFunction(() => (document.getElementById('bode').dataset.curves || '').includes('validated'), null, { timeout: 20000 });
  const s = await bodeState();
  const summary = await page.textContent('#val-summary');
  console.log(`validation #${s.validation}: curves ${s.curves}; ${summary.slice(0, 200)}`);
  assert.equal(s.cells, 16);
  await shot(page, 'frf-bode-validated');
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('Campbell diagram of a new paper-rig model with critical speeds', { timeout: 120000 }, async () => {
  await showTab(page, 'campbell');
  await page.click('#model-create');
  await page.waitForFunction(() => document.getElementById('model-select').value !== '', null, { timeout: 10000 });
  await page.fill('#campbell-form [name=max_rpm]', '12000');
  await page.fill('#campbell-form [name=points]', '61');
  await page.click('#campbell-load');
  await page.waitForFunction(() => Number(document.getElementById('campbell-plot').dataset.branches) > 0, null, { timeout: 60000 });
  const r = await page.evaluate(() => ({
    branches: Number(document.getElementById('campbell-plot').dataset.branches),
    marked: Number(document.getElementById('campbell-plot').dataset.critical),
    rows: [...document.querySelectorAll('#critical-speeds tbody tr')].map((tr) => tr.textContent),
  }));
  console.log(`Campbell: ${r.branches} branches, ${r.marked} critical speeds marked: ${r.rows.join(' | ')}`);
  assert.ok(r.branches >= 4);
  assert.ok(r.marked >= 2 && r.rows.length >= 2, 'critical speeds marked and listed');
  await shot(page, 'campbell');
  assert.deepEqual(unexpectedErrors(errors), []);
});
