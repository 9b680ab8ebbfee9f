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

/** What the Bode and polar views show, with the polar canvases' pixels in each plane's colour. */
const viewsState = () => page.evaluate(() => {
  const v = window.__amb.app.runups.views;
  const s = v.stats();
  s.title = document.getElementById('runup-views-title').textContent;
  s.pixels = {};
  for (const c of document.querySelectorAll('#runup-polar canvas')) {
    const rgb = { amb1: [0x1f, 0x6f, 0xeb], disk: [0xcf, 0x22, 0x2e], amb2: [0x1a, 0x7f, 0x37] }[c.dataset.plane];
    const img = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < img.length; i += 4) {
      if (img[i + 3] > 200 && Math.abs(img[i] - rgb[0]) < 40 && Math.abs(img[i + 1] - rgb[1]) < 40 && Math.abs(img[i + 2] - rgb[2]) < 40) n++;
    }
    s.pixels[c.dataset.plane] = n;
  }
  return s;
});

/** The run's rows as the daemon stores them (GET /runs/{id}/points, every page). */
async function restRows(id) {
  const rows = [];
  let cursor = null;
  do {
    const r = await rest(daemon, 'GET', `/api/v1/runs/${id}/points?limit=500${cursor ? `&cursor=${encodeURIComponent(cursor)}` : ''}`);
    assert.equal(r.status, 200, `points of run ${id}: ${r.status}`);
    rows.push(...r.data.items.map((it) => it.row));
    cursor = r.data.next_cursor;
  } while (cursor);
  return rows;
}

const PLANE_KEYS = ['amb1', 'disk', 'amb2'];

/** The Bode plot has each plane's amplitude and phase with finite values at every row; the polar plots draw. */
async function checkBodePolar(id, baselineId = null) {
  await page.waitForFunction((rid) => window.__amb.app.runups.views.stats().run === rid, String(id), { timeout: 20000 });
  const v = await viewsState();
  const rows = await restRows(id);
  const result = (await rest(daemon, 'GET', `/api/v1/runs/${id}/result`)).data;
  const speeds = rows.map((r) => r.speed_rpm);
  const rising = speeds.filter((s, i) => i === 0 || s > Math.max(...speeds.slice(0, i))).length;
  console.log(`Bode/polar of run #${id}: ${rows.length} rows (${rising} rising in speed); amp ${v.amp.map((s) => `${s.label}:${s.finite}`).join(' ')}; ` +
    `phase ${v.phase.map((s) => `${s.label}:${s.finite}`).join(' ')}; polar ${PLANE_KEYS.map((k) => `${k}: ${v.polar[k].points} pts, ${v.polar[k].marks} speed marks, ` +
    `resonances [${v.polar[k].resonances.join('; ')}], ${v.pixels[k]} px`).join(' | ')}`);
  assert.ok(rows.length >= 10, `run #${id} has ${rows.length} rows`);
  assert.equal(v.ampLog, true, 'Bode amplitude axis is logarithmic');
  for (let i = 0; i < 3; i++) {
    assert.equal(v.amp[i].show, true);
    assert.equal(v.amp[i].finite, rising, `Bode amplitude of ${v.amp[i].label}: ${v.amp[i].finite} finite values for ${rising} rows`);
    assert.equal(v.phase[i].finite, rising, `Bode phase of ${v.phase[i].label}: ${v.phase[i].finite} finite values for ${rising} rows`);
  }
  // the plotted values are the rows' own (amplitude) and the phase unwrapped (the same modulo 360)
  const plotted = await page.evaluate(() => { const v = window.__amb.app.runups.views; return { x: v.amp.data[0], amp: v.amp.data[2], ph: v.phase.data[2] }; });
  const diskRow = rows.find((r) => r.speed_rpm === plotted.x[Math.floor(plotted.x.length / 2)]);
  const k = Math.floor(plotted.x.length / 2);
  assert.ok(Math.abs(plotted.amp[k] - diskRow.planes.disk.amp_um) < 1e-9 * diskRow.planes.disk.amp_um, 'plotted disk amplitude is the row value');
  const dph = ((plotted.ph[k] - diskRow.planes.disk.phase_deg) % 360 + 360) % 360;
  assert.ok(dph < 1e-6 || 360 - dph < 1e-6, `plotted disk phase ${plotted.ph[k]} is not the row's ${diskRow.planes.disk.phase_deg} modulo 360`);
  const top = Math.max(...speeds);
  for (const key of PLANE_KEYS) {
    const p = v.polar[key];
    assert.equal(p.points, rising, `polar ${key}: ${p.points} phasors for ${rising} rows`);
    assert.equal(p.marks, Math.floor(top / 1000) - Math.ceil(Math.min(...speeds) / 1000) + 1, `polar ${key}: ${p.marks} speed marks up to ${top} rpm`);
    assert.ok(v.pixels[key] > 100, `polar ${key}: the curve is not drawn (${v.pixels[key]} pixels in the plane's colour)`);
    const peaks = (result.peaks || []).filter((pk) => pk.plane === key && pk.speed_rpm >= Math.min(...speeds) && pk.speed_rpm <= top);
    assert.equal(p.resonances.length, peaks.length, `polar ${key}: resonance labels ${p.resonances} for peaks ${peaks.map((pk) => pk.speed_rpm)}`);
    peaks.forEach((pk, i) => assert.ok(p.resonances[i].includes(Math.round(pk.speed_rpm).toLocaleString('en-US')), `polar ${key}: label "${p.resonances[i]}" for ${pk.speed_rpm} rpm`));
    // the phasor radius is the x 1x amplitude: the largest drawn radius is the rows' largest |x1x|
    const drawnRows = baselineId ? rows.concat(await restRows(baselineId)) : rows;
    const rmax = Math.max(...drawnRows.map((r) => Math.hypot(...r.planes[key].x1x_um)));
    assert.ok(p.rmax_um >= rmax && p.rmax_um < 2.5 * rmax, `polar ${key}: scale ${p.rmax_um} um for phasors up to ${rmax} um`);
  }
  assert.ok(PLANE_KEYS.some((k2) => v.polar[k2].resonances.length > 0), 'no resonance labelled in any plane of a run-up to 10,000 rpm');
  return v;
}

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
  const v = await checkBodePolar(id);
  assert.equal(v.baseline, null, 'the first run-up is its own baseline: nothing overlaid');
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
  // Bode and polar of the LQG2 run with the PID baseline overlaid; the baseline selector takes it away
  const v = await checkBodePolar(id2, r.baseline);
  assert.equal(v.baseline, r.baseline, `overlaid baseline ${v.baseline}, Table 3 baseline ${r.baseline}`);
  assert.match(v.title, new RegExp(`baseline #${r.baseline}`));
  const baseRows = (await restRows(r.baseline)).length;
  for (let i = 3; i < 6; i++) {
    assert.equal(v.amp[i].show, true, `${v.amp[i].label} not shown`);
    assert.ok(v.amp[i].finite >= baseRows - 2 && v.phase[i].finite >= baseRows - 2, `${v.amp[i].label}: ${v.amp[i].finite} / ${v.phase[i].finite} finite for ${baseRows} rows`);
  }
  for (const key of PLANE_KEYS) assert.ok(v.polar[key].baseline_points >= baseRows - 2, `polar ${key}: baseline ${v.polar[key].baseline_points} points`);
  await page.evaluate(() => document.getElementById('runup-views').scrollIntoView());
  await shot(page, 'runup-bode-polar-baseline');
  await page.selectOption('#runup-baseline', '');
  await page.waitForFunction(() => window.__amb.app.runups.views.stats().baseline === null, null, { timeout: 10000 });
  const off = await viewsState();
  assert.ok(off.amp.slice(3).every((s) => !s.show) && PLANE_KEYS.every((k) => off.polar[k].baseline_points === 0), 'baseline still drawn after choosing none');
  await page.selectOption('#runup-baseline', r.baseline);
  await page.waitForFunction((b) => window.__amb.app.runups.views.stats().baseline === b, r.baseline, { timeout: 10000 });
  await showTab(page, 'runs');
  await page.waitForSelector(`#runs-table tr[data-run-id="${id2}"] a[data-fmt=csv]`);
  const href = await page.getAttribute(`#runs-table tr[data-run-id="${id2}"] a[data-fmt=csv]`, 'href');
  assert.equal(href, `/api/v1/runs/${id2}/result?format=csv`);
  const csv = await rest(daemon, 'GET', href);
  assert.equal(csv.status, 200, `CSV download: ${csv.status} ${csv.text.slice(0, 200)}`);
  await shot(page, 'runs-list');
  assert.deepEqual(unexpectedErrors(errors), []);
});
