#!/usr/bin/env python3
"""Safe supervision of a spinning rotor (issue 12), end to end on a real ambd
with its simulated rig at the default truth (kx +12 %, ki -7 %, 150 us delay).

  - LQG2 swapped in at 3,000 rpm: refused with the reason, or accepted and
    levitated for the hold time -- never a touchdown.
  - A marginal PID (stable on the nominal model by `amb check`, unstable on the
    running rig): refused; with an operator override it is caught by the
    loop's trial window, which falls back to the safe PID before touchdown.
  - Levitations at 3,000 rpm hold with two CPU hogs running (the simulated
    rig falls behind wall time instead; its real-time factor is printed).
  - stop from 10,000 rpm ramps down and sets the rotor down at rest, no fault.
  - A forced touchdown (a wrong rig profile lets the marginal PID in, trial
    window off): clear_fault + levitate levitates again.

Short by default (CI); AMB_SAFETY_FULL=1 runs the issue's full counts and
durations (10 x 60 s LQG2 holds, 20 x 60 s levitations under load).
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, WebSocket, wait_until  # noqa: E402

ARGS = None
TMP = None
FULL = os.environ.get("AMB_SAFETY_FULL") == "1"
J = {"Content-Type": "application/json"}


def setUpModule():
    global TMP
    TMP = tempfile.mkdtemp(prefix="ambd_safety_")


def tearDownModule():
    shutil.rmtree(TMP, ignore_errors=True)


def new_daemon(tag, extra=()):
    return Daemon(ARGS.ambd, os.path.join(TMP, tag + ".sqlite"), list(extra))


def post(d, path, body=None):
    return d.http("POST", path, body if body is not None else {}, headers=J)


def rig(d):
    return d.http("GET", "/api/v1/rig")[2]


def events(d, kind=None):
    items = d.http("GET", "/api/v1/events?limit=500")[2]["items"]
    return [e for e in items if kind is None or e["kind"] == kind]


def trips(d):
    return events(d, "trip")


def levitate_at(d, rpm, timeout=60):
    st, _, r = post(d, "/api/v1/rig/commands", {"command": "levitate"})
    assert st == 200, r
    wait_until(lambda: rig(d)["lifecycle"] == "levitated", 10)
    st, _, r = post(d, "/api/v1/rig/commands", {"command": "speed", "speed_rpm": rpm})
    assert st == 200, r
    wait_until(lambda: abs(rig(d)["speed_rpm"] - rpm) < 0.01 * rpm + 5, timeout)


def hold(d, seconds, interval=0.5):
    """Polls the rig for `seconds`; returns (ok, worst state seen, min real-time factor)."""
    end = time.monotonic() + seconds
    rtf = math.inf
    while time.monotonic() < end:
        s = rig(d)
        rtf = min(rtf, s["rt"].get("realtime_factor", 1.0))
        if s["lifecycle"] != "levitated" or s["fault"] != "none":
            return False, s, rtf
        time.sleep(interval)
    return True, rig(d), rtf


def wait_run(d, run_id, timeout=300):
    def done():
        r = d.http("GET", "/api/v1/runs/%d" % run_id)[2]
        return r if r["state"] not in ("queued", "running") else None
    return wait_until(done, timeout, 0.2)


def start_run(d, body):
    st, _, r = post(d, "/api/v1/runs", body)
    assert st == 202, (st, r)
    return wait_run(d, r["id"])


def safe_id(d):
    return rig(d)["active_controller"]["id"]


def upload_pid_scaled(d, scale):
    """The safe PID with kp scaled: an upload, as a lab would do it."""
    safe = d.http("GET", "/api/v1/controllers/%d" % safe_id(d))[2]
    f = json.loads(json.dumps(safe["file"]))
    for p in f["pid"]:
        p["kp"] *= scale
    f["name"] = "PID kp x%.2f" % scale
    f.pop("checks", None)
    f.pop("plant_hash", None)
    st, _, c = post(d, "/api/v1/controllers", f)
    assert st == 201, c
    return c["id"], f


def amb_check_nominal(controller_file):
    """`amb check` on the nominal paper rig (per-plane plant at rest): what the
    old activation gate judged."""
    path = os.path.join(TMP, "check_%d.json" % os.getpid())
    with open(path, "w") as fh:
        json.dump(controller_file, fh)
    out = subprocess.run([ARGS.amb, "check", "--controller", path], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)


def find_marginal(d):
    """A kp scale stable on the nominal model (by `amb check`), unstable on the
    running rig (by ambd's check): bisect ambd's verdict for the threshold on
    the running rig, take 3 % below it. Call before levitating: a scale that
    passes is swapped in at rest (and the safe PID put back)."""
    def unstable(scale):
        cid, f = upload_pid_scaled(d, scale)
        st, _, p = post(d, "/api/v1/controllers/%d/activate" % cid)
        if st == 200:
            post(d, "/api/v1/controllers/%d/activate" % safe_id_cache[d])
        return (st == 409 and p.get("reason") == "unstable"), cid, f, p
    lo, hi = 0.02, 1.0  # unstable at lo, stable at hi
    for _ in range(9):
        mid = (lo + hi) / 2
        if unstable(mid)[0]:
            lo = mid
        else:
            hi = mid
    scale = 0.97 * hi
    bad, cid, f, p = unstable(scale)
    assert bad, p
    assert amb_check_nominal(f)["stable"], "kp x%.3f is not stable on the nominal model either" % scale
    return cid, scale, p


safe_id_cache = {}


class Hogs:
    """One busy loop per core, as a loaded laptop or CI runner."""

    def __enter__(self):
        n = os.cpu_count() or 2
        self.procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(n)]
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
            p.wait()


class Activation(unittest.TestCase):
    def test_lqg2_at_3000_rpm_refused_or_holds_never_touches_down(self):
        tries, seconds = (10, 60) if FULL else (3, 8)
        d = new_daemon("lqg2")
        try:
            safe = safe_id(d)
            r = start_run(d, {"kind": "design-lqg", "params": {"lqg": {"preset": "LQG2"}}})
            self.assertEqual(r["state"], "completed", r)
            cid = r["result_controller_id"]
            levitate_at(d, 3000)
            outcomes = []
            for i in range(tries):
                st, _, body = post(d, "/api/v1/controllers/%d/activate" % cid)
                if st == 409:
                    self.assertIn(body["reason"], ("unstable", "iso14839_zone_D", "delay_margin", "iso14839_zone_C",
                                                   "delay_margin_floor"))
                    if body["reason"] != "unstable":  # margins are computed for stable loops only
                        self.assertIn("AMB 1 x", json.dumps(body["checks"]["zones"]))
                    outcomes.append("refused: " + body["reason"])
                    continue
                self.assertEqual(st, 200, body)
                ok, s, rtf = hold(d, seconds)
                self.assertTrue(ok, s)
                outcomes.append("held %d s (rtf %.2f)" % (seconds, rtf))
                st, _, body = post(d, "/api/v1/controllers/%d/activate" % safe)
                self.assertEqual(st, 200, body)
            self.assertEqual(trips(d), [])
            print("LQG2 at 3000 rpm:", outcomes, file=sys.stderr)
        finally:
            d.stop()

    def test_marginal_pid_refused_and_with_override_caught_by_the_trial_window(self):
        d = new_daemon("marginal")
        try:
            safe = safe_id(d)
            safe_id_cache[d] = safe
            cid, scale, refusal = find_marginal(d)
            self.assertEqual(refusal["checks"]["profile"]["source"], "simulated truth")
            self.assertTrue(refusal["overridable"] or refusal["decision"] == "refused")
            self.assertGreaterEqual(refusal["checks"]["max_pole_modulus"], 1.0)
            levitate_at(d, 3000)
            caught = 0
            for i in range(10):
                before = len(events(d, "fallback"))
                st, _, body = post(d, "/api/v1/controllers/%d/activate" % cid,
                                   {"override": {"reason": "test: is the trial window a net? try %d" % i}})
                self.assertEqual(st, 200, body)
                self.assertEqual(body["activation_check"]["decision"], "accepted_with_override")
                wait_until(lambda: len(events(d, "fallback")) > before, 20, 0.1)
                s = wait_until(lambda: (lambda s: s if s["active_controller"]["id"] == safe else None)(rig(d)), 5)
                self.assertEqual(s["lifecycle"], "levitated", s)
                self.assertEqual(s["fault"], "none", s)
                caught += 1
            self.assertEqual(trips(d), [])
            self.assertEqual(caught, 10)
            overrides = events(d, "override")
            self.assertEqual(len(overrides), 10)
            self.assertTrue(all("trial window" in o["detail"]["reason"] for o in overrides))
            fb = events(d, "fallback")[0]
            print("marginal PID kp x%.2f: refused (%s); overridden 10x, caught 10x, e.g. %s at %.0f rpm" %
                  (scale, refusal["detail"], fb["cause"], fb["speed_rpm"]), file=sys.stderr)
        finally:
            d.stop()


class Load(unittest.TestCase):
    def test_levitations_hold_at_3000_rpm_with_cpu_hogs(self):
        batches, per_batch, seconds = (4, 5, 60) if FULL else (1, 4, 12)
        results, lock = [], threading.Lock()

        def one(tag):
            d = new_daemon(tag)
            try:
                levitate_at(d, 3000, 120)
                ok, s, rtf = hold(d, seconds, 1.0)
                with lock:
                    results.append((tag, ok, rtf, s["lifecycle"], s["fault"], len(trips(d))))
            except Exception as e:  # noqa: BLE001
                with lock:
                    results.append((tag, False, 0.0, "error", str(e), -1))
            finally:
                d.stop()

        with Hogs():
            for b in range(batches):
                ts = [threading.Thread(target=one, args=("load%d_%d" % (b, i),)) for i in range(per_batch)]
                for t in ts:
                    t.start()
                for t in ts:
                    t.join()
        for r in results:
            print("levitation %s: held %s, min real-time factor %.2f, %s/%s, trips %d" % r, file=sys.stderr)
        self.assertEqual(len(results), batches * per_batch)
        self.assertTrue(all(r[1] and r[5] == 0 for r in results), results)


class Stop(unittest.TestCase):
    def test_stop_from_10000_rpm_ramps_down_and_lands_at_rest(self):
        d = new_daemon("stop")
        try:
            levitate_at(d, 10000, 60)
            t0 = time.monotonic()
            st, _, s = post(d, "/api/v1/rig/commands", {"command": "stop"})
            self.assertEqual(st, 200, s)
            wait_until(lambda: rig(d)["stop"] == "ramp", 2)
            samples = []
            while time.monotonic() - t0 < 40:
                s = rig(d)
                samples.append((time.monotonic() - t0, s["speed_rpm"], s["lifecycle"], s["fault"]))
                if s["lifecycle"] == "configured" and s["speed_rpm"] < 30:
                    break
                time.sleep(0.2)
            self.assertEqual(s["lifecycle"], "configured", samples[-5:])
            self.assertEqual(s["fault"], "none")
            self.assertLess(s["speed_rpm"], 30)
            # Levitated all the way down, and no faster than the ramp (1000 rpm/s).
            for t, rpm, life, fault in samples:
                self.assertEqual(fault, "none")
                if rpm > 100:
                    self.assertEqual(life, "levitated", (t, rpm))
            self.assertGreater(samples[-1][0], 8.0)
            self.assertEqual(trips(d), [])
            print("stop from 10000 rpm: at rest and set down after %.1f s" % samples[-1][0], file=sys.stderr)
        finally:
            d.stop()

    def test_emergency_stop_sets_down_at_once(self):
        d = new_daemon("estop")
        try:
            levitate_at(d, 3000)
            st, _, s = post(d, "/api/v1/rig/commands", {"command": "emergency_stop"})
            self.assertEqual(st, 200)
            wait_until(lambda: rig(d)["lifecycle"] == "configured", 2)
            self.assertEqual([e["cause"] for e in events(d, "command")][0], "emergency_stop")
        finally:
            d.stop()


class Recovery(unittest.TestCase):
    def test_forced_touchdown_then_clear_fault_and_levitate(self):
        d = new_daemon("touchdown", ["--trial-window-s", "0"])
        try:
            safe_id_cache[d] = safe_id(d)
            cid, scale, _ = find_marginal(d)
            # A wrong model: magnets 30 % weaker than nominal (the truth has kx +12 %), so the checks
            # think the marginal PID is comfortable.
            st, _, prof = d.http("PUT", "/api/v1/rig/profile",
                                 {"profile": {"preset": "paper-rig", "kx_scale": 0.7, "name": "a wrong model"}},
                                 headers=J)
            self.assertEqual(st, 200, prof)
            self.assertEqual(prof["source"], "operator model")
            levitate_at(d, 3000)
            st, _, body = post(d, "/api/v1/controllers/%d/activate" % cid, {"override": {"reason": "force a touchdown"}})
            self.assertEqual(st, 200, body)
            wait_until(lambda: rig(d)["lifecycle"] == "fault", 20, 0.05)
            self.assertTrue(trips(d))
            self.assertIsNotNone(rig(d)["alarm"])
            post(d, "/api/v1/rig/commands", {"command": "clear_fault"})
            post(d, "/api/v1/rig/commands", {"command": "levitate"})
            wait_until(lambda: rig(d)["lifecycle"] == "levitated", 10)
            self.assertIsNone(rig(d)["alarm"])
            n = len(trips(d))
            ok, s, _ = hold(d, 5)
            self.assertTrue(ok, s)
            self.assertEqual(len(trips(d)), n)
            ws = WebSocket(d.host, d.port, "/api/v1/stream")
            ws.send_json({"type": "subscribe", "telemetry_hz": 30})
            for _ in range(200):
                m = ws.recv_json()
                if m and m.get("type") == "telemetry":
                    planes = json.dumps(m)
                    self.assertNotIn("NaN", planes)
                    self.assertNotIn("null", planes)
                    break
            ws.close()
        finally:
            d.stop()


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ap.add_argument("--amb", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])
