#!/usr/bin/env python3
"""ambd end to end: a real daemon on a loopback port (--port 0, temporary
database, --auth with tokens made by `ambd token create`), driven over real
HTTP and WebSocket connections.

Covers: HTTP limits (414 / 431 / 400 as problem+json before the close, over
raw sockets), the browser guards (Host 421, Origin 403 on HTTP and on the
WebSocket upgrade, 415 for a POST that is not JSON), tokens (list, revoke,
throttle, log, audit), runs started and watched over the WebSocket (rig, design-lqg, and frf /
runup when the registry has them), results and points, activation of a
designed LQG (200) and refusal of an unstable PID (409 with poles), abort, the
roles (401 / 403 / operator), every OpenAPI path answering, SIGTERM recording
a running run as aborted.
"""
import argparse
import http.client
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, WebSocket, wait_until  # noqa: E402

ARGS = None
D = None
OP = VIEW = None
TMP = None


def setUpModule():
    global D, OP, VIEW, TMP
    TMP = tempfile.mkdtemp(prefix="ambd_it_")
    db = os.path.join(TMP, "ambd.sqlite")
    OP = subprocess.check_output([ARGS.ambd, "token", "create", "--role", "operator", "--db", db], text=True).strip()
    VIEW = subprocess.check_output([ARGS.ambd, "token", "create", "--role", "viewer", "--db", db], text=True).strip()
    D = Daemon(ARGS.ambd, db, ["--auth"])


def tearDownModule():
    if D:
        D.stop()
    shutil.rmtree(TMP, ignore_errors=True)


def op(method, path, body=None, **kw):
    return D.http(method, path, body, token=OP, **kw)


def start_run(body):
    st, h, r = op("POST", "/api/v1/runs", body)
    assert st == 202, (st, r)
    assert h["Location"] == "/api/v1/runs/%d" % r["id"]
    return r["id"]


def wait_run(run_id, timeout=120):
    def done():
        st, _, r = op("GET", "/api/v1/runs/%d" % run_id)
        return r if r["state"] not in ("queued", "running") else None
    return wait_until(done, timeout)


def kind_registered(kind):
    st, _, r = op("POST", "/api/v1/runs", {"kind": kind, "params": {"__probe__": 1}})
    return not (st == 422 and r.get("pointer") == "/kind")


class Watcher:
    """A WebSocket subscriber collecting every message on a thread."""

    def __init__(self, hz=30, token=None):
        token = token or VIEW
        self.ws = WebSocket(D.host, D.port, "/api/v1/stream?access_token=" + token)
        assert self.ws.status == 101, self.ws.head
        self.msgs = []
        self.lock = threading.Lock()
        hello = self.ws.recv_json()
        assert hello["type"] == "hello", hello
        self.msgs.append(hello)
        self.ws.send_json({"type": "subscribe", "telemetry_hz": hz, "events": True})
        self.t = threading.Thread(target=self._run, daemon=True)
        self.t.start()

    def _run(self):
        try:
            while True:
                m = self.ws.recv_json()
                if m is None:
                    return
                with self.lock:
                    self.msgs.append(m)
        except (OSError, ConnectionError):
            return

    def of(self, type_, **match):
        with self.lock:
            return [m for m in self.msgs if m["type"] == type_ and all(m.get(k) == v for k, v in match.items())]

    def close(self):
        self.ws.close()


class Rest(unittest.TestCase):
    def test_health_needs_no_token(self):
        st, _, r = D.http("GET", "/api/v1/health")
        self.assertEqual(st, 200)
        self.assertEqual(r["status"], "ok")
        self.assertEqual(r["database"], "ok")

    def test_roles(self):
        st, h, r = D.http("GET", "/api/v1/rig")
        self.assertEqual(st, 401)
        self.assertIn("problem+json", h["Content-Type"])
        self.assertEqual(D.http("GET", "/api/v1/rig", token="nope")[0], 401)
        self.assertEqual(D.http("GET", "/api/v1/rig", token=VIEW)[0], 200)
        self.assertEqual(D.http("GET", "/api/v1/whoami", token=VIEW)[2]["role"], "viewer")
        st, _, r = D.http("POST", "/api/v1/rig/commands", {"command": "clear_fault"}, token=VIEW)
        self.assertEqual(st, 403)
        self.assertEqual(r["status"], 403)
        self.assertEqual(D.http("POST", "/api/v1/rig/commands", {"command": "clear_fault"}, token=OP)[0], 200)
        ws = WebSocket(D.host, D.port, "/api/v1/stream")
        self.assertEqual(ws.status, 401)
        ws.close()

    def test_bad_bodies(self):
        st, _, r = op("POST", "/api/v1/rig/commands", {"command": "speed", "speed_rpm": 20000})
        self.assertEqual((st, r["pointer"]), (422, "/speed_rpm"))
        st, _, r = op("POST", "/api/v1/runs", {"kind": "rig", "colour": 1})
        self.assertEqual((st, r["pointer"]), (422, "/colour"))
        self.assertEqual(op("POST", "/api/v1/runs", "{not json")[0], 400)
        # The limit is enforced from Content-Length, before the body is read.
        sock = socket.create_connection((D.host, D.port), timeout=10)
        sock.sendall(("POST /api/v1/models HTTP/1.1\r\nHost: x\r\nAuthorization: Bearer %s\r\n"
                      "Content-Type: application/json\r\nContent-Length: %d\r\n\r\n" % (OP, 4 * 1024 * 1024 + 10)).encode())
        self.assertIn(b" 413 ", sock.recv(4096).split(b"\r\n")[0] + b" ")
        sock.close()

    def test_idempotency_over_http(self):
        body = {"name": "idem", "preset": "paper-rig"}
        a = op("POST", "/api/v1/models", body, headers={"Idempotency-Key": "it-1"})
        b = op("POST", "/api/v1/models", body, headers={"Idempotency-Key": "it-1"})
        self.assertEqual(a[0], 201)
        self.assertEqual(a[2]["id"], b[2]["id"])
        self.assertEqual(op("POST", "/api/v1/models", {"name": "other", "preset": "paper-rig"},
                            headers={"Idempotency-Key": "it-1"})[0], 422)

    def test_every_openapi_path_answers(self):
        st, _, doc = D.http("GET", "/api/v1/openapi.json")
        self.assertEqual(st, 200)
        model = op("POST", "/api/v1/models", {"name": "oa", "preset": "paper-rig"})[2]["id"]
        run = start_run({"kind": "record", "params": {"seconds": 0.3, "rate_hz": 50}})
        self.assertEqual(wait_run(run)["state"], "completed")
        controller = op("GET", "/api/v1/controllers?limit=500")[2]["items"][-1]["id"]  # the safe PID
        activation = op("POST", "/api/v1/controllers/%d/activate" % controller, {})[2]["activation_id"]
        # a token of its own for tokens/{id} (revoking OP or VIEW would lock the other tests out)
        subprocess.run([ARGS.ambd, "token", "create", "--role", "viewer", "--db", os.path.join(TMP, "ambd.sqlite")],
                       check=True, capture_output=True)
        token = op("GET", "/api/v1/tokens")[2]["items"][0]["id"]
        self.assertNotIn(token, (1, 2))
        checked = 0
        for path, ops in doc["paths"].items():
            for method in ops:
                p = path
                if "{id}" in p:
                    i = (model if p.startswith("/api/v1/models") else run if p.startswith("/api/v1/runs")
                         else activation if p.startswith("/api/v1/activations")
                         else token if p.startswith("/api/v1/tokens") else controller)
                    p = p.replace("{id}", str(i))
                st, _, r = op(method.upper(), p, {} if method == "post" else None)
                self.assertNotIn(st, (404, 405), "%s %s -> %s %s" % (method, p, st, r))
                checked += 1
        print("openapi: %d operations answered" % checked)
        self.assertGreaterEqual(checked, 20)


class RunsOverWebSocket(unittest.TestCase):
    def test_rig_run_watched_over_websocket(self):
        w = Watcher(hz=30)
        try:
            # virtual clock: 1 s of rig time, deterministic (a real-time run on this shared machine trips the
            # watchdog of run_rig's own loop, which keeps the default of 3 overruns)
            run = start_run({"kind": "rig", "params": {"seconds": 1.0, "speed_rpm": 1200}})
            r = wait_run(run, 60)
            self.assertEqual(r["state"], "completed", r)
            wait_until(lambda: w.of("run_state", run_id=run, state="completed"), 10)
            self.assertTrue(w.of("run_state", run_id=run, state="running"))
            self.assertTrue(w.of("run_progress", run_id=run))
            st, _, res = op("GET", "/api/v1/runs/%d/result" % run)
            self.assertEqual(st, 200)
            self.assertEqual(res["lifecycle"], "levitated")
            self.assertEqual(res["ticks_executed"], 10000)  # 1 s at 10 kHz
            st, h, csv = op("GET", "/api/v1/runs/%d/result?format=csv" % run)
            self.assertEqual(st, 200)
            self.assertIn("text/csv", h["Content-Type"])
            self.assertEqual(r["provenance"]["rig"]["backend"], "sim")
            # telemetry: 30 Hz, increasing seq, the three planes
            time.sleep(0.5)
            tel = w.of("telemetry")
            self.assertGreater(len(tel), 10)
            self.assertEqual(set(tel[-1]["planes"]), {"amb1", "disk", "amb2"})
            self.assertEqual(len(tel[-1]["currents_A"]), 4)
            with w.lock:
                seqs = [m["seq"] for m in w.msgs]
            self.assertEqual(seqs, sorted(seqs))
            self.assertEqual(len(seqs), len(set(seqs)))
            print("websocket: %d messages, %d telemetry" % (len(seqs), len(tel)))
        finally:
            w.close()

    def test_design_lqg_then_activate_and_unstable_pid_refused(self):
        w = Watcher(hz=0)
        try:
            run = start_run({"kind": "design-lqg", "params": {"lqg": {"preset": "LQG2"}}})
            r = wait_run(run)
            self.assertEqual(r["state"], "completed", r)
            cid = r["controller_id"]
            wait_until(lambda: w.of("run_state", run_id=run, state="completed"), 10)
            st, _, c = op("GET", "/api/v1/controllers/%d" % cid)
            self.assertEqual((st, c["run_id"]), (200, run))
            st, _, rig = op("POST", "/api/v1/controllers/%d/activate" % cid)
            if st == 409 and rig.get("overridable"):  # issue 12: judged on the running rig; override with a reason
                self.assertIn(rig["reason"], ("iso14839_zone_C", "iso14839_zone_D"), rig)
                st, _, rig = op("POST", "/api/v1/controllers/%d/activate" % cid,
                                {"override": {"reason": "integration test: LQG2 zone C"}})
            self.assertEqual(st, 200, rig)
            self.assertEqual(rig["active_controller"]["id"], cid)
            wait_until(lambda: [m for m in w.of("rig_state") if m["state"]["active_controller"]["id"] == cid], 10)

            bad = wait_run(start_run({"kind": "design-pid", "params": {"pid": [{"kp": -20000, "ki": 0, "kd": 16}]}}))
            st, _, p = op("POST", "/api/v1/controllers/%d/activate" % bad["controller_id"])
            self.assertEqual(st, 409, p)
            self.assertEqual(p["reason"], "unstable")
            self.assertTrue(p["checks"]["poles"])
            self.assertGreater(p["checks"]["max_pole_modulus"], 1.0)
            self.assertEqual(op("GET", "/api/v1/rig")[2]["active_controller"]["id"], cid)
            # back to the safe PID for the other tests
            safe = op("GET", "/api/v1/controllers?limit=500")[2]["items"][-1]["id"]
            self.assertEqual(op("POST", "/api/v1/controllers/%d/activate" % safe)[0], 200)
        finally:
            w.close()

    def test_abort(self):
        w = Watcher(hz=0)
        try:
            run = start_run({"kind": "record", "params": {"seconds": 60, "rate_hz": 100}})
            wait_until(lambda: op("GET", "/api/v1/runs/%d" % run)[2]["state"] == "running", 10)
            # The record owns the live rig: a second live run is refused. A private simulated rig-time run
            # (kind rig) is not a live run and is accepted since issue 13 (it used to be 409 here).
            self.assertEqual(op("POST", "/api/v1/runs", {"kind": "frf", "params": {"live": True, "frequencies_hz": [20]}})[0], 409)
            self.assertEqual(op("POST", "/api/v1/runs", {"kind": "rig", "params": {"seconds": 0.1}})[0], 202)
            st, _, r = op("POST", "/api/v1/runs/%d/abort" % run)
            self.assertEqual((st, r["state"]), (202, "aborted"))
            wait_until(lambda: w.of("run_state", run_id=run, state="aborted"), 10)
            wait_until(lambda: "run_id" not in op("GET", "/api/v1/rig")[2], 10)
        finally:
            w.close()

    def test_frf_if_registered(self):
        if not kind_registered("frf"):
            self.skipTest("frf is not in codec::run_kinds() yet")
        w = Watcher(hz=0)
        try:
            run = start_run({"kind": "frf", "params": {"frequencies": {"start_hz": 20, "stop_hz": 200, "count": 3,
                                                                        "spacing": "log"}}})
            r = wait_run(run, 240)
            self.assertEqual(r["state"], "completed", r)
            st, _, pts = op("GET", "/api/v1/runs/%d/points?limit=500" % run)
            self.assertEqual(len(pts["items"]), 3)
            self.assertEqual(len(w.of("run_point", run_id=run)), 3)
            st, _, res = op("GET", "/api/v1/runs/%d/result" % run)
            self.assertEqual(len(res["frequencies_hz"]), 3)
        finally:
            w.close()

    def test_runup_if_registered(self):
        if not kind_registered("runup"):
            self.skipTest("runup is not in codec::run_kinds() yet")
        run = start_run({"kind": "runup", "params": {"max_rpm": 3000}})
        r = wait_run(run, 240)
        self.assertEqual(r["state"], "completed", r)
        st, _, pts = op("GET", "/api/v1/runs/%d/points?limit=5" % run)
        self.assertGreater(len(pts["items"]), 0)


JSON = {"Content-Type": "application/json"}  # on every POST, bodyless ones too


class RunRequests(unittest.TestCase):
    def test_parameters_checked_against_each_other_before_a_run_starts(self):
        before = len(op("GET", "/api/v1/runs?limit=500")[2]["items"])
        for body, pointer in [({"kind": "runup", "params": {"max_rpm": 800}}, "/params/max_rpm"),
                              ({"kind": "runup", "params": {"table3_at_rpm": [1e9]}}, "/params/table3_at_rpm/0"),
                              ({"kind": "step-test", "params": {"t_on_s": 1.0}}, "/params/t_on_s")]:
            st, h, p = op("POST", "/api/v1/runs", body)
            self.assertEqual((st, p.get("pointer")), (422, pointer), p)
            self.assertIn("problem+json", h["Content-Type"])
        self.assertIn("900", op("POST", "/api/v1/runs", {"kind": "runup", "params": {"max_rpm": 800}})[2]["detail"])
        self.assertEqual(len(op("GET", "/api/v1/runs?limit=500")[2]["items"]), before)

    def test_simulated_runup_leaves_the_live_rig_to_the_operator(self):
        # A daemon of its own: levitating the shared one would change the rig the other tests find.
        d = Daemon(ARGS.ambd, os.path.join(TMP, "operator.sqlite"))
        try:
            st, _, r = d.http("POST", "/api/v1/runs", {"kind": "runup", "params": {"accel_rpm_s": 20}})
            self.assertEqual(st, 202, r)
            wait_until(lambda: d.http("GET", "/api/v1/runs/%d" % r["id"])[2]["state"] == "running", 60)
            st, _, rig = d.http("POST", "/api/v1/rig/commands", {"command": "levitate"})
            self.assertEqual(st, 200, rig)
            self.assertNotIn("run_id", rig)
            self.assertEqual(d.http("GET", "/api/v1/runs/%d" % r["id"])[2]["state"], "running")
            self.assertEqual(d.http("POST", "/api/v1/runs/%d/abort" % r["id"], headers=JSON)[0], 202)
        finally:
            d.stop()

    def test_the_run_queue_is_bounded(self):
        """Issue 12: 500 design POSTs were all accepted with a queue of 328. Now every one is answered, 202 or
        429 with Retry-After, the queue never holds more than --max-queued-runs (16), and the daemon stays
        healthy."""
        import concurrent.futures
        bound = 16
        samples = []
        stop = threading.Event()

        def sample():
            while not stop.is_set():
                items = op("GET", "/api/v1/runs?state=queued&limit=500")[2]["items"]
                samples.append(len(items))
                time.sleep(0.02)

        sampler = threading.Thread(target=sample)
        sampler.start()
        try:
            with concurrent.futures.ThreadPoolExecutor(16) as pool:
                answers = list(pool.map(lambda _: op("POST", "/api/v1/runs", {"kind": "design-pid"}), range(500)))
        finally:
            stop.set()
            sampler.join()
        codes = [a[0] for a in answers]
        self.assertEqual(len(codes), 500)
        self.assertEqual(set(codes) - {202, 429}, set(), codes)
        accepted, refused = codes.count(202), codes.count(429)
        print("queue: %d accepted, %d refused with 429, at most %d queued in %d samples"
              % (accepted, refused, max(samples), len(samples)))
        self.assertGreater(refused, 0)
        self.assertGreaterEqual(accepted, bound)
        self.assertLessEqual(max(samples), bound)
        for st, h, p in answers:
            if st == 429:
                self.assertGreaterEqual(int(h["Retry-After"]), 1)
                self.assertIn("problem+json", h["Content-Type"])
                self.assertEqual(p["status"], 429)
        t0 = time.monotonic()
        self.assertEqual(D.http("GET", "/api/v1/health")[2]["status"], "ok")
        self.assertLess(time.monotonic() - t0, 2.0)
        wait_until(lambda: not op("GET", "/api/v1/runs?state=queued")[2]["items"]
                   and not op("GET", "/api/v1/runs?state=running")[2]["items"], 300, 0.5)
        self.assertEqual(op("POST", "/api/v1/runs", {"kind": "design-pid"})[0], 202)


def raw_exchange(data, timeout=15):
    """Sends raw bytes, reads until the server closes: (status, headers, body). A TCP reset
    instead of an answer raises (ConnectionResetError), which fails the test."""
    sock = socket.create_connection((D.host, D.port), timeout=timeout)
    try:
        sock.sendall(data)
        out = b""
        while True:
            chunk = sock.recv(65536)
            if not chunk:
                break
            out += chunk
    finally:
        sock.close()
    head, _, body = out.partition(b"\r\n\r\n")
    lines = head.decode(errors="replace").split("\r\n")
    headers = {k.strip().lower(): v.strip() for k, v in (l.split(":", 1) for l in lines[1:] if ":" in l)}
    return int(lines[0].split(" ")[1]), headers, body


class HttpLimits(unittest.TestCase):
    """Oversized and garbage requests get a problem+json answer before the close, not a reset."""

    def check_problem(self, status, headers, body, want):
        self.assertEqual(status, want, body[:300])
        self.assertIn("application/problem+json", headers.get("content-type", ""))
        self.assertEqual(json.loads(body)["status"], want)
        self.assertEqual(headers.get("connection", "").lower(), "close")

    def host(self):
        return "Host: 127.0.0.1:%d\r\n" % D.port

    def test_9kb_url_is_414(self):
        t0 = time.monotonic()
        st, h, b = raw_exchange(("GET /api/v1/health?pad=%s HTTP/1.1\r\n%s\r\n" % ("a" * 9000, self.host())).encode())
        print("9 kB URL: %d in %.1f ms" % (st, 1000 * (time.monotonic() - t0)))
        self.check_problem(st, h, b, 414)

    def test_20kb_url_is_414(self):
        st, h, b = raw_exchange(("GET /api/v1/health?pad=%s HTTP/1.1\r\n%s\r\n" % ("a" * 20000, self.host())).encode())
        self.check_problem(st, h, b, 414)

    def test_20kb_headers_are_431(self):
        big = "".join("X-Pad-%d: %s\r\n" % (i, "b" * 1000) for i in range(20))
        st, h, b = raw_exchange(("GET /api/v1/health HTTP/1.1\r\n%s%s\r\n" % (self.host(), big)).encode())
        self.check_problem(st, h, b, 431)

    def test_garbage_request_lines_are_400(self):
        for garbage in (b"HELLO WORLD\r\n\r\n", b"GET /api/v1/health HTTP/9.x\r\n\r\n",
                        b"GET /api/v1/health HTTP/1.1\r\nno colon here\r\n\r\n", b"\x16\x03\x01\x02\x00\x01\x00\r\n\r\n"):
            st, h, b = raw_exchange(garbage)
            self.check_problem(st, h, b, 400)

    def test_the_daemon_still_serves_after_all_that(self):
        self.assertEqual(D.http("GET", "/api/v1/health")[0], 200)


class BrowserGuards(unittest.TestCase):
    """Host and Origin on HTTP and on the WebSocket upgrade; JSON on every POST."""

    def test_host_evil_example_is_421(self):
        st, h, r = D.http("GET", "/api/v1/rig", token=VIEW, headers={"Host": "evil.example"})
        self.assertEqual(st, 421, r)
        self.assertIn("problem+json", h["Content-Type"])
        self.assertEqual(r["host"], "evil.example")
        st, _, r = op("POST", "/api/v1/rig/commands", {"command": "levitate"}, headers={"Host": "evil.example:%d" % D.port})
        self.assertIn(st, (421, 403), r)
        self.assertFalse(op("GET", "/api/v1/rig")[2]["levitate_command"])
        for host in ("127.0.0.1:%d" % D.port, "localhost:%d" % D.port, "localhost"):
            self.assertEqual(D.http("GET", "/api/v1/health", headers={"Host": host})[0], 200, host)

    def test_foreign_origin_is_403_and_no_cors_headers(self):
        st, h, r = op("POST", "/api/v1/rig/commands", {"command": "levitate"}, headers={"Origin": "http://localhost:1"})
        self.assertEqual(st, 403, r)
        self.assertEqual(r["origin"], "http://localhost:1")
        self.assertFalse(op("GET", "/api/v1/rig")[2]["levitate_command"])
        st, h, _ = op("GET", "/api/v1/rig", headers={"Origin": "http://127.0.0.1:%d" % D.port})
        self.assertEqual(st, 200)
        self.assertFalse([k for k in h if k.lower().startswith("access-control-")], h)

    def test_websocket_upgrade_checks_origin_and_host_before_accepting(self):
        ws = WebSocket(D.host, D.port, "/api/v1/stream?access_token=" + VIEW, headers={"Origin": "http://localhost:1"})
        self.assertEqual(ws.status, 403, ws.head)
        ws.close()
        ws = WebSocket(D.host, D.port, "/api/v1/stream?access_token=" + VIEW,
                       headers={"Origin": "http://127.0.0.1:%d" % D.port})
        self.assertEqual(ws.status, 101, ws.head)
        ws.close()
        key = "dGhlIHNhbXBsZSBub25jZQ=="
        st, _, _ = raw_exchange(("GET /api/v1/stream?access_token=%s HTTP/1.1\r\nHost: evil.example\r\n"
                                 "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Key: %s\r\n"
                                 "Sec-WebSocket-Version: 13\r\n\r\n" % (VIEW, key)).encode())
        self.assertEqual(st, 421)

    def test_post_without_json_content_type_is_415(self):
        c = http.client.HTTPConnection(D.host, D.port, timeout=30)
        c.request("POST", "/api/v1/runs/1/abort", headers={"Authorization": "Bearer " + OP})  # no body, no type
        r = c.getresponse()
        self.assertEqual(r.status, 415, r.read())
        c.close()
        st, _, p = op("POST", "/api/v1/rig/commands", '{"command":"levitate"}', headers={"Content-Type": "text/plain"})
        self.assertEqual(st, 415, p)
        self.assertFalse(op("GET", "/api/v1/rig")[2]["levitate_command"])


class Tokens(unittest.TestCase):
    """Listing and revoking tokens (CLI and REST), the throttle over HTTP, the log and the audit.
    Its own daemon: the throttle locks 127.0.0.1 out for a minute."""

    def test_list_revoke_throttle_log_audit(self):
        db = os.path.join(TMP, "tokens.sqlite")
        tok = lambda *a: subprocess.run([ARGS.ambd, "token", *a, "--db", db], text=True, capture_output=True, check=True)
        op_token = tok("create", "--role", "operator").stdout.strip()
        viewer = tok("create", "--role", "viewer").stdout.strip()
        spare = tok("create", "--role", "viewer").stdout.strip()
        d = Daemon(ARGS.ambd, db, ["--auth"])
        try:
            self.assertEqual(d.http("GET", "/api/v1/rig", token=viewer)[0], 200)
            listed = tok("list").stdout
            print(listed)
            self.assertNotIn("amb_", listed)
            rows = [l.split() for l in listed.splitlines()[1:]]
            self.assertEqual([r[1] for r in rows], ["viewer", "viewer", "operator"])
            self.assertNotEqual(rows[1][3], "-")  # the viewer token was just used
            self.assertEqual(rows[0][3], "-")
            st, _, page = d.http("GET", "/api/v1/tokens", token=op_token)
            self.assertEqual(st, 200)
            self.assertNotIn("amb_", json.dumps(page))
            spare_id, viewer_id = page["items"][0]["id"], page["items"][1]["id"]
            # revoke over the CLI and over REST
            self.assertIn("revoked", tok("revoke", str(viewer_id)).stdout)
            st, _, r = d.http("POST", "/api/v1/tokens/%d/revoke" % spare_id, token=op_token)
            self.assertEqual((st, r["revoked"]), (200, True))
            self.assertEqual(d.http("GET", "/api/v1/rig", token=viewer)[0], 401)  # failure 1
            self.assertEqual(d.http("GET", "/api/v1/rig", token=spare)[0], 401)   # failure 2
            self.assertEqual(d.http("GET", "/api/v1/rig", token=op_token)[0], 200)
            # guesses: throttled after 10 failures, refused at once (not slowed down)
            codes = [d.http("GET", "/api/v1/rig", token="amb_guess%d" % i)[0] for i in range(8)]
            self.assertEqual(codes, [401] * 8)
            t0 = time.monotonic()
            st, h, p = d.http("GET", "/api/v1/rig", token="amb_guess_more")
            print("throttled answer after %.1f ms: %d Retry-After %s" % (1000 * (time.monotonic() - t0), st, h.get("Retry-After")))
            self.assertEqual(st, 429, p)
            self.assertGreaterEqual(int(h["Retry-After"]), 1)
            self.assertEqual(d.http("GET", "/api/v1/rig", token=op_token)[0], 429)  # the right one too, from here
            self.assertEqual(d.http("GET", "/api/v1/health")[0], 200)              # no token: not throttled
            audit = [json.loads(l) for l in tok("audit", "--limit", "100").stdout.splitlines()]
            outcomes = [a["outcome"] for a in audit]
            print("audit outcomes:", outcomes)
            self.assertEqual(outcomes.count("unknown_token"), 8)
            self.assertEqual(outcomes.count("revoked_token"), 2)
            self.assertEqual(outcomes.count("throttled"), 1)
            self.assertEqual(outcomes.count("revoked"), 2)
            self.assertEqual(outcomes.count("created"), 3)
            self.assertNotIn("amb_guess", json.dumps(audit))
        finally:
            d.proc.terminate()
            d.proc.wait(timeout=20)
            log = d.proc.stderr.read()
            d.stop()
        self.assertIn("token refused (unknown_token) from 127.0.0.1: GET /api/v1/rig", log)
        self.assertIn("token refused (revoked_token id %d)" % viewer_id, log)
        self.assertIn("throttling tokens from 127.0.0.1", log)


class Shutdown(unittest.TestCase):
    def test_sigterm_records_running_run_aborted(self):
        db = os.path.join(TMP, "term.sqlite")
        d = Daemon(ARGS.ambd, db)
        st, _, r = d.http("POST", "/api/v1/runs", {"kind": "record", "params": {"seconds": 60}})
        self.assertEqual(st, 202)
        wait_until(lambda: d.http("GET", "/api/v1/runs/%d" % r["id"])[2]["state"] == "running", 10)
        self.assertEqual(d.stop("term"), 0)
        d2 = Daemon(ARGS.ambd, db)
        try:
            self.assertEqual(d2.http("GET", "/api/v1/runs/%d" % r["id"])[2]["state"], "aborted")
        finally:
            d2.stop()


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ap.add_argument("--amb")
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])
