// Mode shapes (issue 16): a click on the 1st critical speed of the paper rig's closed-loop Campbell diagram
// opens its shape along the shaft. The shape the page draws is the daemon's (GET .../campbell, the
// critical speed's mode_shape), value for value; the disk moves more than both AMB planes (the 1st bending
// mode, with the bearings near its nodes); every node's orbit whirls as the critical speed's branch does.
// The undamped planar modes come from GET .../modes?shapes=true, and bad query input answers problem+json.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { useDashboard, unexpectedErrors, shot, showTab, rest } from './lib/harness.mjs';

const dash = useDashboard({ hash: '#campbell' });

const nearest = (zs, z) => zs.reduce((b, v, k) => (Math.abs(v - z) < Math.abs(zs[b] - z) ? k : b), 0);

test('the 1st critical speed opens its mode shape: the disk moves most, drawn as the REST numbers', { timeout: 180000 }, async () => {
  const { page, daemon, errors } = dash;
  await showTab(page, 'campbell');
  await page.click('#model-create');
  await page.waitForFunction(() => document.getElementById('model-select').value !== '', null, { timeout: 10000 });
  await page.click('#campbell-load');
  await page.waitForFunction(() => document.querySelectorAll('#critical-speeds tbody tr').length > 1, null, { timeout: 60000 });
  // another shape first, so the click is what brings up the 1st critical's
  await page.selectOption('#shape-select', { index: 1 });
  await page.click('#critical-speeds tbody tr:first-child');
  const id = await page.evaluate(() => document.getElementById('model-select').value);
  const rs = await rest(daemon, 'GET', `/api/v1/models/${id}/campbell?max_rpm=12000&points=61`);
  assert.equal(rs.status, 200);
  const d = rs.data.campbell;
  const c = d.critical_speeds[0];
  const s = c.mode_shape;
  const shown = await page.evaluate(() => {
    const v = window.__amb.app.campbell.shapes;
    return { title: document.getElementById('shape-plot').dataset.title, x: v.plot.data[0], major: v.plot.data[1],
      minor: v.plot.data[2], stations: JSON.parse(document.getElementById('shape-plot').dataset.stations),
      orbitNodes: document.getElementById('shape-orbits').dataset.nodes, selected: document.querySelector('#critical-speeds tr.selected') !== null };
  });
  assert.ok(shown.title.startsWith(`critical ${Math.round(c.speed_rpm)}`) || shown.title.includes(`branch ${c.branch} ${c.whirl}`), shown.title);
  assert.ok(shown.selected, 'the clicked row is marked');
  assert.deepEqual(shown.major, s.major, 'the drawn amplitudes are the REST numbers');
  assert.deepEqual(shown.minor, s.minor);
  assert.deepEqual(shown.x, s.z_m.map((z) => z * 1000));
  const st = d.stations;
  const at = (z) => s.major[nearest(s.z_m, z)];
  const disk = at(st.disks_m[0]);
  const ambs = st.amb_actuators_m.map(at);
  console.log(`1st critical ${c.speed_rpm.toFixed(0)} rpm ${c.whirl}: disk ${disk.toFixed(3)}, AMB planes ${ambs.map((a) => a.toFixed(3)).join(', ')}, sensors ${st.amb_sensors_m.map(at).map((a) => a.toFixed(3)).join(', ')}`);
  assert.ok(ambs.length === 2 && ambs.every((a) => disk > a), 'the disk moves more than both AMB planes');
  // the page's station labels are these amplitudes, and plane_amplitude (monitor planes) agrees: disk largest
  assert.deepEqual(shown.stations.filter((x) => x.kind === 'disk').map((x) => x.amplitude), [disk]);
  assert.deepEqual(shown.stations.filter((x) => x.kind === 'AMB').map((x) => x.amplitude), ambs);
  assert.equal(c.plane_amplitude.indexOf(Math.max(...c.plane_amplitude)), 1, 'of the monitor planes, the disk (the middle one)');
  assert.ok(s.whirl.every((w) => w === c.whirl), `every node whirls ${c.whirl}`);
  // a node's orbit: x(t) = Re(X e^{it}); major = |A_f| + |A_b| with A_f = (X + iY)/2, |A_b| = |X - iY|/2
  const k = nearest(s.z_m, st.disks_m[0]);
  const [xr, xi] = s.x[k], [yr, yi] = s.y[k];
  const major = Math.hypot(xr - yi, xi + yr) / 2 + Math.hypot(xr + yi, xi - yr) / 2;
  assert.ok(Math.abs(major - s.major[k]) < 1e-12, `major ${major} vs ${s.major[k]}`);
  assert.ok(shown.orbitNodes.split(',').length >= 8, 'orbit ellipses drawn along the shaft');
  await shot(page, 'mode-shape-critical');
  assert.deepEqual(unexpectedErrors(errors), []);
});

test('undamped planar mode shapes from /modes?shapes=true, and bad query input as problem+json', { timeout: 60000 }, async () => {
  const { page, daemon, errors } = dash;
  const id = await page.evaluate(() => document.getElementById('model-select').value);
  const r = await rest(daemon, 'GET', `/api/v1/models/${id}/modes?shapes=true&boundary=supported&count=4`);
  assert.equal(r.status, 200);
  const m = r.data.undamped_planar_shapes.modes;
  assert.equal(m.length, 4);
  assert.ok(m.every((x) => x.mode_shape.whirl.every((w) => w === 'line')), 'a planar mode moves on a line');
  await page.selectOption('#shape-select', { label: (await page.$$eval('#shape-select option', (o) => o.map((x) => x.textContent))).find((t) => t.startsWith('undamped planar 1')) });
  const drawn = await page.evaluate(() => window.__amb.app.campbell.shapes.plot.data[1]);
  assert.deepEqual(drawn, m[0].mode_shape.major);
  await shot(page, 'mode-shape-planar');
  for (const q of ['shapes=maybe', 'boundary=clamped', 'count=0']) {
    const b = await rest(daemon, 'GET', `/api/v1/models/${id}/modes?${q}`);
    assert.equal(b.status, 400, q);
    assert.match(b.headers.get('content-type'), /application\/problem\+json/);
    assert.equal(b.data.parameter, q.split('=')[0]);
  }
  assert.deepEqual(unexpectedErrors(errors), []);
});
