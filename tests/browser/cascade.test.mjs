// Full-spectrum cascade (issue 16): a run-up from the form stores a full spectrum per tracking block, served
// by GET /api/v1/runs/{id}/cascade (JSON and binary float32) and drawn as a heat map on the run-up view. The
// synchronous response is forward whirl at +1x (a 60 s run-up, drawn in under 1 s): in most rows above 1,000 rpm the brightest cell the page
// draws sits on the bin of +rpm/60, and it is the REST answer's largest bin. Draw time goes to perf.json.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { useDashboard, unexpectedErrors, shot, showTab, waitRunDone, rest, recordPerf } from './lib/harness.mjs';

const dash = useDashboard({ hash: '#runups' });

test('the cascade of a run-up has its energy at +1x (forward whirl), drawn from the REST numbers', { timeout: 360000 }, async () => {
  const { page, daemon, errors } = dash;
  await showTab(page, 'runups');
  // a 60 s run-up (the size for the draw-time goal): 10,000 rpm at 10,000/60 rpm/s
  await page.fill('#runup-form [name=max_rpm]', '10000');
  await page.fill('#runup-form [name=accel_rpm_s]', String(10000 / 60));
  await page.fill('#runup-form [name=unbalance_kg_m]', '1e-5');
  const n = await page.evaluate(() => window.__amb.problems().length);
  await page.click('#runup-start');
  await waitRunDone(page, '#runup-progress', { kind: 'runup', problemsBefore: n, timeoutMs: 300000 });
  const id = await page.evaluate(() => document.getElementById('runup-plot').dataset.runId);
  await page.waitForFunction(() => Number(document.getElementById('cascade-plot').dataset.rows) > 0, null, { timeout: 30000 });
  const r = await rest(daemon, 'GET', `/api/v1/runs/${id}/cascade?plane=disk`);
  assert.equal(r.status, 200);
  const rows = r.data.rows;
  const shown = await page.evaluate(() => {
    const v = window.__amb.app.runups.cascade;
    const rowsShown = v.data.rows;
    return { n: Number(document.getElementById('cascade-plot').dataset.rows), drawMs: v.drawMs,
      disk: rowsShown.map((x) => x.amplitude_m.disk), speeds: rowsShown.map((x) => x.speed_rpm) };
  });
  assert.equal(shown.n, rows.length);
  assert.deepEqual(shown.disk, rows.map((x) => x.amplitude_m.disk), 'the page draws the REST amplitudes');
  // +1x: the largest bin of a row is the one nearest +rpm/60 (within one bin) in most rows above 1,000 rpm
  const fast = rows.filter((x) => x.speed_rpm > 1000);
  const at1x = fast.filter((x) => {
    const a = x.amplitude_m.disk;
    let best = 0;
    for (let i = 1; i < a.length; i += 1) if (a[i] > a[best]) best = i;
    return Math.abs((best - x.bins) * x.df_hz - x.speed_rpm / 60) <= x.df_hz;
  });
  // and the backward side at -1x holds less than the forward side at +1x, row by row
  const fwdOverBwd = fast.filter((x) => {
    const a = x.amplitude_m.disk;
    const k = Math.round(x.speed_rpm / 60 / x.df_hz);
    return a[x.bins + k] > a[x.bins - k];
  });
  console.log(`cascade of run #${id}: ${rows.length} spectra (${rows[0].df_hz.toFixed(1)} Hz bins, +-${rows[0].bins} bins); ` +
    `peak at +1x in ${at1x.length}/${fast.length} rows above 1,000 rpm; +1x > -1x in ${fwdOverBwd.length}; drawn in ${shown.drawMs.toFixed(1)} ms`);
  assert.ok(fast.length >= 20, `${fast.length} rows above 1,000 rpm`);
  assert.ok(at1x.length >= 0.8 * fast.length, 'the energy is at 1x');
  assert.ok(fwdOverBwd.length >= 0.9 * fast.length, 'unbalance whirls forward');
  assert.ok(shown.drawMs < 1000, `a 60 s run-up's cascade draws in under 1 s (${shown.drawMs.toFixed(0)} ms)`);
  // the binary form carries the same float32 numbers
  const b = await fetch(`${daemon.url}/api/v1/runs/${id}/cascade?plane=disk&format=binary`);
  assert.equal(b.status, 200);
  const f = new Float32Array(await b.arrayBuffer());
  const width = 5 + 2 * rows[0].bins + 1;
  assert.equal(f[0], rows[0].index);
  assert.deepEqual([...f.subarray(5, width)], rows[0].amplitude_m.disk.map((v) => Math.fround(v)));
  for (const q of ['plane=shaft', 'format=xml']) {
    const bad = await rest(daemon, 'GET', `/api/v1/runs/${id}/cascade?${q}`);
    assert.equal(bad.status, 400, q);
    assert.match(bad.headers.get('content-type'), /application\/problem\+json/);
  }
  assert.equal((await rest(daemon, 'GET', '/api/v1/runs/99999/cascade')).status, 404);
  recordPerf({ cascade_rows: rows.length, cascade_draw_ms: shown.drawMs });
  await page.evaluate(() => document.getElementById('runup-cascade').scrollIntoView());
  await shot(page, 'cascade');
  assert.deepEqual(unexpectedErrors(errors), []);
});
