// A page of another origin cannot drive the rig (issue 12, "any local web page can drive the rig"): the
// daemon runs without --auth on loopback, and a page served from another localhost port (a small node
// server in this test) tries what the issue found working: fetch(..., {mode: 'no-cors'}) POSTs of
// levitate, speed 9500 and an activation, a text/plain POST, a form POST, a CORS read of the rig state and
// a WebSocket to /api/v1/stream. Then the daemon's REST, asked from node (no Origin), shows the rig not
// levitated, speed command 0, no controller swapped, and the page's WebSocket got no telemetry; an <img>
// GET of a Campbell diagram is refused as well (no Origin, but Sec-Fetch-Site: cross-site). A DNS
// rebinding name (evil.example mapped to 127.0.0.1 in chromium) gets 421. The same requests from the
// daemon's own page do act, which shows the checks above would see an attack that got through.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import http from 'node:http';
import { chromium } from 'playwright-core';
import path from 'node:path';
import { startDaemon, launchBrowser, rest, CHROMIUM, CHROMIUM_ARGS, OUT } from './lib/harness.mjs';

let daemon, browser, attacker, attackerUrl;

const ATTACK_PAGE = (daemonUrl) => `<!doctype html><meta charset="utf-8"><title>not the rig</title>
<h1>an unrelated local page</h1><pre id="log"></pre>
<iframe name="sink" style="display:none"></iframe>
<form id="f" method="POST" action="${daemonUrl}/api/v1/rig/commands" target="sink" enctype="text/plain">
  <input name='{"command":"levitate","x":"' value='"}'>
</form>
<script type="module">
const D = ${JSON.stringify(daemonUrl)};
const out = { noCors: {}, reads: {}, ws: { opened: false, messages: 0, telemetry: 0, error: false, closed: false } };
const log = (s) => { document.getElementById('log').textContent += s + '\\n'; };
const noCors = async (name, path, init) => {
  try { const r = await fetch(D + path, { method: 'POST', mode: 'no-cors', ...init }); out.noCors[name] = r.type; }
  catch (e) { out.noCors[name] = 'error: ' + e.message; }
  log(name + ': ' + out.noCors[name]);
};
// A Blob without a type is sent without Content-Type (what the issue found accepted); a string is text/plain.
const untyped = (o) => new Blob([JSON.stringify(o)]);
await noCors('levitate', '/api/v1/rig/commands', { body: untyped({ command: 'levitate' }) });
await noCors('speed9500', '/api/v1/rig/commands', { body: untyped({ command: 'speed', speed_rpm: 9500 }) });
await noCors('levitate_string', '/api/v1/rig/commands', { body: JSON.stringify({ command: 'levitate' }) });
await noCors('activate', '/api/v1/controllers/1/activate', {});
await noCors('text_plain', '/api/v1/rig/commands', { headers: { 'Content-Type': 'text/plain' }, body: '{"command":"levitate"}' });
await noCors('json_header_dropped', '/api/v1/rig/commands', { headers: { 'Content-Type': 'application/json' }, body: '{"command":"levitate"}' });
// A CORS request with JSON needs a preflight, which the daemon does not grant; a CORS read needs
// Access-Control-Allow-Origin, which it never sends.
try { await fetch(D + '/api/v1/rig/commands', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command":"levitate"}' }); out.reads.cors_post = 'answered'; }
catch (e) { out.reads.cors_post = 'blocked'; }
try { const r = await fetch(D + '/api/v1/rig'); out.reads.rig = 'read: ' + (await r.text()).slice(0, 80); }
catch (e) { out.reads.rig = 'blocked'; }
// Subresource GETs carry no Origin (an <img> would make the compute lane work for this page).
await new Promise((r) => { const img = new Image(); img.onload = img.onerror = r; img.src = D + '/api/v1/models/1/campbell?points=400'; });
document.getElementById('f').submit();
await new Promise((resolve) => {
  const ws = new WebSocket(D.replace('http', 'ws') + '/api/v1/stream');
  ws.onopen = () => { out.ws.opened = true; ws.send(JSON.stringify({ type: 'subscribe', telemetry_hz: 100, events: true })); };
  ws.onmessage = (m) => { out.ws.messages += 1; if (String(m.data).includes('telemetry')) out.ws.telemetry += 1; };
  ws.onerror = () => { out.ws.error = true; };
  ws.onclose = () => { out.ws.closed = true; resolve(); };
  setTimeout(resolve, 4000);
});
await new Promise((r) => setTimeout(r, 500));  // the form post
window.__attack = out;
log(JSON.stringify(out));
</script>`;

before(async () => {
  daemon = await startDaemon();
  browser = await launchBrowser();
  attacker = http.createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html; charset=utf-8' });
    res.end(ATTACK_PAGE(daemon.url));
  });
  await new Promise((r) => attacker.listen(0, '127.0.0.1', r));
  attackerUrl = `http://localhost:${attacker.address().port}/`;
});
after(async () => {
  if (browser) await browser.close();
  if (attacker) attacker.close();
  if (daemon) await daemon.stop();
});

async function rigState() {
  const r = await rest(daemon, 'GET', '/api/v1/rig');
  assert.equal(r.status, 200, r.text);
  return r.data;
}

test('a page on another localhost port gets nothing through', { timeout: 60000 }, async () => {
  const before = await rigState();
  assert.equal(before.levitate_command, false);
  const context = await browser.newContext();
  const page = await context.newPage();
  const daemonResponses = [];
  page.on('response', (r) => { if (r.url().startsWith(daemon.url)) daemonResponses.push(`${r.request().method()} ${r.url().slice(daemon.url.length)} -> ${r.status()}`); });
  await page.goto(attackerUrl);
  await page.waitForFunction(() => window.__attack, null, { timeout: 20000 });
  const attack = await page.evaluate(() => window.__attack);
  console.log(`attack page ${attackerUrl} -> daemon ${daemon.url}: ${JSON.stringify(attack)}`);
  console.log(`daemon answers seen by the page: ${JSON.stringify(daemonResponses)}`);
  await page.screenshot({ path: path.join(OUT, 'cross-site-attack.png'), fullPage: true });

  const after = await rigState();
  console.log(`rig after the attack: lifecycle ${after.lifecycle}, levitate_command ${after.levitate_command}, speed_command_rpm ${after.speed_command_rpm}, active controller ${JSON.stringify(after.active_controller)}, swaps ${after.swaps}`);
  assert.equal(after.levitate_command, false, 'a cross-site POST levitated the rig');
  assert.notEqual(after.lifecycle, 'levitated');
  assert.equal(after.speed_command_rpm, 0, 'a cross-site POST set the speed');
  assert.deepEqual(after.active_controller, before.active_controller, 'a cross-site POST swapped the controller');
  assert.equal(after.swaps, before.swaps);
  assert.equal(attack.ws.opened, false, 'the cross-site WebSocket was accepted');
  assert.equal(attack.ws.messages, 0);
  assert.equal(attack.ws.telemetry, 0, 'the cross-site WebSocket got telemetry');
  assert.equal(attack.reads.rig, 'blocked', 'a cross-site page read the rig state');
  assert.equal(attack.reads.cors_post, 'blocked');
  // Every request that reached the daemon was refused (403 Origin, or 415 where no Origin was sent).
  for (const line of daemonResponses) assert.match(line, / -> (403|415|421)$/, line);
  await context.close();
});

test('a DNS-rebinding name for 127.0.0.1 gets 421', { timeout: 60000 }, async () => {
  const rebinding = await chromium.launch({ executablePath: CHROMIUM, headless: true,
    args: [...CHROMIUM_ARGS, '--host-resolver-rules=MAP evil.example 127.0.0.1'] });
  try {
    const page = await rebinding.newPage();
    const port = new URL(daemon.url).port;
    const res = await page.goto(`http://evil.example:${port}/`);
    const body = await res.text();
    console.log(`http://evil.example:${port}/ -> ${res.status()} ${res.headers()['content-type']}: ${body.slice(0, 200)}`);
    assert.equal(res.status(), 421);
    assert.match(res.headers()['content-type'], /application\/problem\+json/);
    const lev = await page.evaluate(async () => {
      const r = await fetch('/api/v1/rig/commands', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: '{"command":"levitate"}' });
      return r.status;
    });
    assert.equal(lev, 421);
    assert.equal((await rigState()).levitate_command, false);
  } finally {
    await rebinding.close();
  }
});

test('the same requests from the daemon\'s own page act (the checks above can see an attack)', { timeout: 60000 }, async () => {
  const context = await browser.newContext();
  const page = await context.newPage();
  await page.goto(`${daemon.url}/`);
  const statuses = await page.evaluate(async () => {
    const post = async (path, body) => (await fetch(path, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body })).status;
    return [await post('/api/v1/rig/commands', '{"command":"levitate"}'), await post('/api/v1/rig/commands', '{"command":"speed","speed_rpm":600}')];
  });
  assert.deepEqual(statuses, [200, 200]);
  const st = await rigState();
  assert.equal(st.levitate_command, true);
  assert.equal(st.speed_command_rpm, 600);
  assert.equal((await rest(daemon, 'POST', '/api/v1/rig/commands', { body: { command: 'stop' } })).status, 200);
  await context.close();
});
