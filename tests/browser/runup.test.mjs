// A short run-up started from the form fills the amplitude-versus-speed plot (log y, paper Figs. 13-15)
// and the Table 3 comparison; a second run-up with PID + LQG2 shows ratios to the PID baseline. If the
// daemon does not register the "runup" kind yet, this fails saying so (it must not pass).

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { startDaemon, launchBrowser, openDashboard, unexpectedErrors, shot, showTab, waitRunDone, openapiMentions, rest } from './lib/harness.mjs';

let daemon, browser, page, context, errors;
before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  ({ page, context, errors } = await openDashboard(browser, daemon, { hash: '#runups' }));
});
after(async () => {
  if (context) await context.close();
  if (browser) await browser.close();
  if (daemon) await daemon.stop();
});

async function runupFromForm({ maxRpm, accel, unbalance, controllerId = '' }) {
  await showTab(page, 'runups');
  await page.fill('#runup-form [name=max_rpm]', String(maxRpm));
  await page.fill('#runup-form [name=accel_rpm_s]', String(accel));
  await page.fill('#runup-form [name=unbalance_kg_m]', String(unbalance));
  await page.selectOption('#runup-form [name=controller_id]', controllerId);
  const n = await page.evaluate(() => window.__amb.problems().length);
  await page.click('#runup-start');
  try {
    await waitRunDone(page, '#runup-progress', { kind: 'runup', problemsBefore: n, timeoutMs: 300000 });
  } catch (e) {
    const listed = await openapiMentions(daemon, 'runup');
    throw new Error(`${e.message}${listed ? '' : ' (GET /api/v1/openapi.json does not mention "runup" either)'}`);
  }
  return page.evaluate(() => document.getElementById('runup-plot').dataset.runId);
}

test('a run-up from the form fills the amplitude plot and Table 3', { timeout: 360000 }, async () => {
  const id = await runupFromForm({ maxRpm: 10000, accel: 1000, unbalance: 1e-5 });
  await page.waitForFunction(() => Number(document.getElementById('table3').dataset.rows) >= 1, null, { timeout: 20000 });
  const info = await page.evaluate(() => {
    const cells = [...document.querySelectorAll('#table3 tbody td[data-field]')].map((td) => ({ plane: td.dataset.plane, field: td.dataset.field, text: td.firstChild ? td.firstChild.textContent : '' }));
    return { points: Number(document.getElementById('runup-plot').dataset.points), cells };
  });
  console.log(`run-up #${id}: ${info.points} speed points; Table 3 cells ${info.cells.map((c) => `${c.plane}.${c.field}=${c.text}`).join(' ')}`);
  assert.ok(info.points >= 10, `amplitude plot has ${info.points} points`);
  const live = await page.evaluate(() => window.__amb.app.runPointsSeen);
  console.log(`run_point events seen on the stream during the run-up: ${live}`);
  assert.ok(live > 0, 'no run_point events arrived during the run-up (docs/API.md: one per revolution block)');
  assert.equal(info.cells.length, 9, 'Table 3 row has 3 planes x (low, 1st, 2nd)');
  // the page shows what the daemon found: a number, or "none" exactly where result.table3 has null
  const t3 = (await rest(daemon, 'GET', `/api/v1/runs/${id}/result`)).data.table3;
  for (const c of info.cells) {
    const row = t3.rows.find((r) => r.plane === c.plane);
    const v = row[c.field];
    if (typeof v === 'number') assert.equal(Number(c.text), Number(v.toPrecision(3)), `Table 3 ${c.plane}.${c.field}`);
    else assert.equal(c.text, 'none', `Table 3 ${c.plane}.${c.field} (daemon: ${v})`);
  }
  for (const c of info.cells.filter((x) => x.field !== 'second_um')) {
    assert.ok(Number.isFinite(Number(c.text)), `Table 3 ${c.plane}.${c.field} (low speed and 1st resonance) is "${c.text}"`);
  }
  const missing = info.cells.filter((c) => c.text === 'none').map((c) => `${c.plane}.${c.field}`);
  if (missing.length) console.log(`note: the daemon's run-up found no peak for ${missing.join(', ')} (result.table3 has null there)`);
  // the plotted curve is on a log axis and has positive values for each plane
  const series = await page.evaluate(() => {
    const u = window.__amb.app.runups.plot;
    return { distr: u.scales.y.distr, nonNull: u.data.slice(1).map((s) => s.filter((v) => v != null).length) };
  });
  assert.equal(series.distr, 3, 'amplitude axis is logarithmic');
  for (const n of series.nonNull) assert.ok(n > 0, `a plane has no plotted amplitude: ${series.nonNull}`);
  await shot(page, 'runup-pid');
});

test('Table 3 compares a PID + LQG2 run-up with the PID baseline (ratios)', { timeout: 360000 }, async () => {
  // a controller to run with: designed through the API (the controllers panel has its own test)
  const d = await rest(daemon, 'POST', '/api/v1/runs', { body: { kind: 'design-lqg', params: { lqg: { preset: 'LQG2' } } } });
  assert.equal(d.status, 202, `design-lqg: ${d.status} ${d.text}`);
  const runId = d.data && d.data.id !== undefined ? d.data.id : String(d.headers.get('location')).split('/').pop();
  let run;
  for (let i = 0; i < 240; i++) {
    run = (await rest(daemon, 'GET', `/api/v1/runs/${runId}`)).data;
    if (['completed', 'failed', 'aborted', 'interrupted'].includes(run.state)) break;
    await new Promise((r) => setTimeout(r, 500));
  }
  assert.equal(run.state, 'completed', `design-lqg run: ${JSON.stringify(run)}`);
  assert.ok(run.controller_id !== undefined && run.controller_id !== null, `design run has no controller_id: ${JSON.stringify(run)}`);
  await page.evaluate(() => window.__amb.app.controllers.refresh());
  await page.waitForSelector(`#runup-form [name=controller_id] option[value="${run.controller_id}"]`, { state: 'attached' });
  const id2 = await runupFromForm({ maxRpm: 10000, accel: 1000, unbalance: 1e-5, controllerId: String(run.controller_id) });
  await page.waitForFunction(() => Number(document.getElementById('table3').dataset.rows) >= 2, null, { timeout: 20000 });
  const r = await page.evaluate((rid) => {
    const row = document.querySelector(`#table3 tbody tr[data-run-id="${rid}"]`);
    const base = document.querySelector('#table3 tbody tr.baseline');
    const numeric = (tr) => [...tr.querySelectorAll('td[data-field]')].map((td) => td.dataset.missing !== 'true');
    const a = numeric(row), b = numeric(base);
    return { ratios: [...row.querySelectorAll('.ratio')].map((s) => s.textContent).filter((t) => t.includes('%')),
      both: a.filter((x, i) => x && b[i]).length, baseline: base.dataset.runId };
  }, String(id2));
  console.log(`run-up #${id2} (PID+LQG2) vs baseline #${r.baseline}: ${r.ratios.join(', ')}`);
  assert.ok(r.both >= 6, 'low speed and 1st resonance in both rows');
  assert.equal(r.ratios.length, r.both, `a ratio for every value present in both rows: ${r.ratios}`);
  await shot(page, 'runup-table3-compare');
  await showTab(page, 'runs');
  await page.waitForSelector(`#runs-table tr[data-run-id="${id2}"] a[data-fmt=csv]`);
  const href = await page.getAttribute(`#runs-table tr[data-run-id="${id2}"] a[data-fmt=csv]`, 'href');
  assert.equal(href, `/api/v1/runs/${id2}/result?format=csv`);
  const csv = await rest(daemon, 'GET', href);
  assert.equal(csv.status, 200, `CSV download: ${csv.status} ${csv.text.slice(0, 200)}`);
  await shot(page, 'runs-list');
  assert.deepEqual(unexpectedErrors(errors), []);
});
