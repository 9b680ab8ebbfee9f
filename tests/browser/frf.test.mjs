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

// Damping on the Campbell diagram and API 684 margins (issue 16): the table's zeta, AF and separation margins
// are recomputed here from the API's answer (interpolating the branch's zeta on the speed grid), and the
// plot's pixels carry the damping bands' colours.
test('Campbell branches coloured by damping, with API 684 AF and separation margins', { timeout: 120000 }, async () => {
  await showTab(page, 'campbell');
  await page.fill('#campbell-form [name=op_min_rpm]', '1000');
  await page.fill('#campbell-form [name=op_max_rpm]', '4500');
  await page.waitForFunction(() => document.querySelector('#critical-speeds tbody tr')?.dataset.sm !== '', null, { timeout: 10000 });
  const r = await page.evaluate(async () => {
    const f = document.getElementById('campbell-form');
    const q = new URLSearchParams({ max_rpm: f.max_rpm.value, points: f.points.value });
    const res = await fetch(`/api/v1/models/${f.model_id.value}/campbell?${q}`);
    const d = (await res.json()).campbell;
    const rows = [...document.querySelectorAll('#critical-speeds tbody tr')].map((tr) => ({
      zeta: Number(tr.dataset.zeta), af: Number(tr.dataset.af), sm: Number(tr.dataset.sm), verdict: tr.lastChild.textContent,
      required: tr.children[7].textContent }));
    const canvas = document.querySelector('#campbell-plot canvas');
    const px = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
    const seen = new Set();
    for (let i = 0; i < px.length; i += 4) seen.add(`${px[i]},${px[i + 1]},${px[i + 2]}`);
    return { d, rows, seen: [...seen], legend: document.getElementById('campbell-legend').children.length };
  });
  const s = r.d.speeds_rpm;
  assert.equal(r.rows.length, r.d.critical_speeds.length);
  r.d.critical_speeds.forEach((c, k) => {
    const z = r.d.branches[c.branch].zeta;
    let i = 1;
    while (i < s.length - 1 && s[i] < c.speed_rpm) i += 1;
    const t = (c.speed_rpm - s[i - 1]) / (s[i] - s[i - 1]);
    const zeta = z[i - 1] + t * (z[i] - z[i - 1]);
    const af = 1 / (2 * zeta);
    const sm = (100 * (c.speed_rpm - 4500)) / 4500;  // every critical lies above 4,500 rpm
    assert.ok(Math.abs(r.rows[k].zeta - zeta) < 1e-12, `zeta ${r.rows[k].zeta} vs ${zeta}`);
    assert.ok(Math.abs(r.rows[k].af - af) < 1e-9 * af);
    assert.ok(Math.abs(r.rows[k].sm - sm) < 1e-9 * sm);
    const req = af < 2.5 ? 0 : 10 + 17 * (1 - 1 / (af - 1.5));
    assert.equal(r.rows[k].verdict, req === 0 || sm >= req ? 'meets' : 'too close');
  });
  // The 1st bending pair at ~4,700 rpm has AF ~17, so 4 % above a 4,500 rpm range is too close (API 684
  // asks for ~26 %); the well-damped bearing modes need no margin.
  assert.ok(r.rows.some((x) => x.verdict === 'too close') && r.rows.some((x) => x.verdict === 'meets'));
  console.log(`Campbell damping: ${r.rows.map((x) => `zeta ${x.zeta.toFixed(3)} AF ${x.af.toFixed(2)} SM ${x.sm.toFixed(0)} % (${x.verdict})`).join(' | ')}`);
  assert.equal(r.legend, 4, 'four damping bands in the legend');
  const bands = ['207,34,46', '191,135,0', '26,127,55', '31,111,235'].filter((c) => r.seen.includes(c));
  assert.ok(bands.length >= 2, `branches drawn in the damping bands' colours (found ${bands.join(' ')})`);
  // Every plot exports its picture and its data: the CSV has the x column, one per branch and the 1x line,
  // and as many rows as speeds; the PNG is a PNG.
  const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#campbell-plot [data-export=csv]')]);
  const text = await (await import('node:fs/promises')).readFile(await csv.path(), 'utf8');
  const lines = text.trim().split('\n');
  assert.equal(csv.suggestedFilename(), 'campbell-plot.csv');
  assert.equal(lines.length, s.length + 1, 'a header and one row per speed');
  assert.equal(lines[0].split(',').length, r.d.branches.length + 2);
  assert.ok(lines[0].includes('"1x"'));
  assert.equal(Number(lines[1].split(',')[0]), s[0]);
  const [png] = await Promise.all([page.waitForEvent('download'), page.click('#campbell-plot [data-export=png]')]);
  const bytes = await (await import('node:fs/promises')).readFile(await png.path());
  assert.deepEqual([...bytes.subarray(0, 4)], [0x89, 0x50, 0x4e, 0x47], 'PNG signature');
  assert.ok(bytes.length > 5000);
  await shot(page, 'campbell-damping');
  assert.deepEqual(unexpectedErrors(errors), []);
});
