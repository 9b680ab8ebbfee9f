#!/usr/bin/env python3
"""Control before computation, against a real ambd (issue 12).

With 8 concurrent expensive GETs running (Campbell diagrams at the limit,
points=400 and max_rpm=30000, each re-asked as soon as it is answered), on
the control lane:
  - /api/v1/health answers with p99 < 50 ms over 200 requests;
  - a rig command reaches the rig: the time from POST /rig/commands until
    GET /api/v1/rig shows it (speed_command_rpm 0) is < 100 ms, for
    {"command":"speed","speed_rpm":0} and for {"command":"stop"}.
Then the same with two CPU hogs (Python busy loops, one per core) on top,
reported only (the issue bounds the first case).
The compute lane meanwhile sheds load: a full queue is 503 + Retry-After,
and a request that waited longer than --compute-timeout is 503 without
being computed (a second daemon with one compute thread, a queue of 1 and a
2 s timeout shows both).
Every timing is printed; the bounds are the issue's.
"""
import argparse
import json
import multiprocessing
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, wait_until  # noqa: E402,F401

ARGS = None
TMP = None
CAMPBELL_AT_LIMIT = "/api/v1/models/%d/campbell?points=400&max_rpm=30000"


def setUpModule():
    global TMP
    TMP = tempfile.mkdtemp(prefix="ambd_lanes_")


def tearDownModule():
    shutil.rmtree(TMP, ignore_errors=True)


def hog(stop):
    x = 0
    while not stop.is_set():
        for _ in range(100000):
            x += 1


class CampbellLoad:
    """n threads, each asking for a Campbell diagram at the limit again as soon as it is answered."""

    def __init__(self, d, model, n=8):
        self.d, self.path, self.stop = d, CAMPBELL_AT_LIMIT % model, threading.Event()
        self.answers, self.lock, self.asking = [], threading.Lock(), 0
        self.threads = [threading.Thread(target=self.run, daemon=True) for _ in range(n)]
        for t in self.threads:
            t.start()

    def run(self):
        while not self.stop.is_set():
            t0 = time.monotonic()
            with self.lock:
                self.asking += 1
            try:
                st, h, _ = self.d.http("GET", self.path, raw=True)
            except OSError:
                return
            finally:
                with self.lock:
                    self.asking -= 1
            with self.lock:
                self.answers.append((st, time.monotonic() - t0))
            if st == 503:
                time.sleep(min(5, int(h.get("Retry-After", "1"))))

    def in_flight(self):
        with self.lock:
            return self.asking

    def summary(self):
        with self.lock:
            a = list(self.answers)
        ok = [s for st, s in a if st == 200]
        return {"answered": len(a), "200": len(ok), "503": sum(1 for st, _ in a if st == 503),
                "other": sorted({st for st, _ in a if st not in (200, 503)}),
                "mean_200_s": round(sum(ok) / len(ok), 2) if ok else None}

    def close(self):
        self.stop.set()


def percentile(xs, p):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(p / 100.0 * (len(xs) - 1))))]


def health_latencies(d, n=200):
    out = []
    for _ in range(n):
        t0 = time.monotonic()
        st, _, _ = d.http("GET", "/api/v1/health", raw=True)
        out.append(time.monotonic() - t0)
        assert st == 200, st
    return out


def command_until_rig_shows(d, command, check):
    """Seconds from sending `command` until GET /api/v1/rig satisfies `check` (the POST's own answer counts)."""
    t0 = time.monotonic()
    st, _, state = d.http("POST", "/api/v1/rig/commands", command)
    assert st == 200, (st, state)
    while not check(state):
        st, _, state = d.http("GET", "/api/v1/rig")
        if time.monotonic() - t0 > 10:
            raise AssertionError("the rig never showed %s: %s" % (command, state))
    return time.monotonic() - t0


def measure_control(d, label):
    """Health p99 and two command timings (each command measured 5 times, worst kept)."""
    lat = health_latencies(d)
    p50, p99, mx = (1000 * percentile(lat, 50), 1000 * percentile(lat, 99), 1000 * max(lat))
    speed0, stop = [], []
    at = lambda rpm: (lambda s: abs(s["speed_command_rpm"] - rpm) < 0.5)  # rad/s <-> rpm round trip
    for _ in range(5):
        command_until_rig_shows(d, {"command": "speed", "speed_rpm": 3000}, at(3000))
        speed0.append(command_until_rig_shows(d, {"command": "speed", "speed_rpm": 0}, at(0)))
        command_until_rig_shows(d, {"command": "speed", "speed_rpm": 3000}, at(3000))
        stop.append(command_until_rig_shows(d, {"command": "stop"}, at(0)))
        command_until_rig_shows(d, {"command": "levitate"}, lambda s: s["levitate_command"])
    st = d.http("GET", "/api/v1/rig")[2]
    r = {"health_p50_ms": round(p50, 2), "health_p99_ms": round(p99, 2), "health_max_ms": round(mx, 2),
         "speed0_worst_ms": round(1000 * max(speed0), 2), "stop_worst_ms": round(1000 * max(stop), 2),
         "load": os.getloadavg()[0], "rig": "%s %s" % (st["lifecycle"], st["fault"])}
    print("%s: %s" % (label, json.dumps(r)), flush=True)
    return r


class ControlBeforeComputation(unittest.TestCase):
    def test_control_lane_under_campbell_load_and_cpu_hogs(self):
        d = Daemon(ARGS.ambd, os.path.join(TMP, "lanes.sqlite"), ["--levitate"])
        load = None
        stop = multiprocessing.Event()
        hogs = []
        try:
            st, _, model = d.http("POST", "/api/v1/models", {"name": "paper", "preset": "paper-rig"})
            self.assertEqual(st, 201, model)
            t0 = time.monotonic()
            st, _, _ = d.http("GET", CAMPBELL_AT_LIMIT % model["id"], raw=True)
            self.assertEqual(st, 200)
            print("one Campbell diagram at the limit, alone: %.2f s" % (time.monotonic() - t0), flush=True)
            # The rig is asked to levitate (--levitate); the timings are of the commands reaching the rig's
            # command state (GET /rig), which does not depend on whether the simulated rig, starved by this very
            # load, has touched down meanwhile (its lifecycle is printed with the numbers).
            load = CampbellLoad(d, model["id"])
            time.sleep(1.0)  # every compute thread busy, the rest queued
            quiet = measure_control(d, "8 Campbell GETs running")
            quiet["in_flight"] = load.in_flight()
            for _ in range(os.cpu_count() or 2):
                p = multiprocessing.Process(target=hog, args=(stop,), daemon=True)
                p.start()
                hogs.append(p)
            time.sleep(1.0)
            hogged = measure_control(d, "8 Campbell GETs + %d CPU hogs" % len(hogs))
            print("with hogs, Campbell requests in flight at the end: %d" % load.in_flight(), flush=True)
            print("campbell load: %s" % json.dumps(load.summary()), flush=True)
            del hogged
            # The bounds, for the Campbell load; with the hogs on top the numbers are reported only.
            self.assertLess(quiet["health_p99_ms"], 50, quiet)
            self.assertLess(quiet["speed0_worst_ms"], 100, quiet)
            self.assertLess(quiet["stop_worst_ms"], 100, quiet)
            self.assertEqual(quiet["in_flight"], 8, "the Campbell load was not running throughout")
            self.assertEqual(load.summary()["other"], [])
        finally:
            stop.set()
            for p in hogs:
                p.join(5)
            if load:
                load.close()
            d.stop(timeout=30)


class ComputeLaneSheds(unittest.TestCase):
    def test_full_queue_is_503_and_a_stale_request_is_not_computed(self):
        d = Daemon(ARGS.ambd, os.path.join(TMP, "shed.sqlite"),
                   ["--http-threads", "1", "--compute-queue", "1", "--compute-timeout", "2"])
        try:
            model = d.http("POST", "/api/v1/models", {"name": "paper", "preset": "paper-rig"})[2]["id"]
            path = CAMPBELL_AT_LIMIT % model
            answers = {}

            def ask(key):
                t0 = time.monotonic()
                st, h, body = d.http("GET", path, raw=True)
                answers[key] = (st, h, json.loads(body) if st != 200 else None, time.monotonic() - t0)

            first = threading.Thread(target=ask, args=("running",))
            first.start()
            wait_until(lambda: d.http("GET", "/api/v1/health")[0] == 200, 5)
            time.sleep(0.3)  # the first one computes
            second = threading.Thread(target=ask, args=("queued",))
            second.start()
            time.sleep(0.3)  # the second one waits in the queue of one
            ask("refused")
            st, h, p, took = answers["refused"]
            print("queue full: %d in %.1f ms, Retry-After %s, %s" % (st, 1000 * took, h.get("Retry-After"), p), flush=True)
            self.assertEqual(st, 503)
            self.assertIn("problem+json", h["Content-Type"])
            self.assertGreaterEqual(int(h["Retry-After"]), 1)
            self.assertLess(took, 5)  # refused at once, not after waiting
            self.assertEqual(d.http("GET", "/api/v1/rig")[0], 200)  # the control lane is not full
            first.join(300)
            second.join(300)
            st, _, _, took = answers["running"]
            print("computed: %d in %.2f s" % (st, took), flush=True)
            self.assertEqual(st, 200)
            st, h, p, took2 = answers["queued"]
            print("stale in the queue: %d after %.2f s: %s" % (st, took2, p), flush=True)
            if took < 2.0:
                self.skipTest("the first Campbell took %.2f s, under the 2 s timeout: nothing went stale" % took)
            self.assertEqual(st, 503, p)
            self.assertIn("not computed", p["detail"])
            self.assertLess(took2, took + 1.0)  # answered when it left the queue, without computing
        finally:
            d.stop(timeout=30)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0], "-v", *rest])
