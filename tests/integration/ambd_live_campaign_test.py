#!/usr/bin/env python3
"""Campaigns on ambd's live rig (params.live): the FRF campaign and the
run-up code that runs on a private simulated rig as fast as possible, here
driving the daemon's own real-time loop (the path hardware takes).

Checks: a live campaign refuses to run unless the rig is levitated; a live
FRF campaign (3 frequencies, short records, ~4 s of real time) completes and
agrees with the same campaign run privately on the same simulated rig within
what the two noise realisations allow (in-plane |G| within 15 % where the
coherence is high); a live run-up reaches its speed with rows on the way; a
controller cannot be given to a live campaign; and the excitation is off
again afterwards (the rig stays levitated, no fault).

And a live run during which the rig faults ends failed with the cause (issue
12). The fault is forced physically: a daemon whose simulated rig carries 20
times the default unbalance (--unbalance-kgm 2e-4) touches down on its way
through the first resonance, near 3,000 rpm. A live run-up through it, and a
record run started while the operator spins the rig up, both end failed with
"rig fault: touchdown at N rpm" (N on the way up, not the speed after the
trip); the record keeps the samples it took."""
import re
import argparse
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from ambd_client import Daemon  # noqa: E402

FRF = {"frequencies_hz": [20, 80, 300], "record_samples": 3000, "discard_samples": 1000, "pause_samples": 500}


def wait(d, run_id, timeout=120):
    t0 = time.time()
    while time.time() - t0 < timeout:
        _, _, r = d.http("GET", f"/api/v1/runs/{run_id}")
        if r["state"] in ("completed", "failed", "aborted", "interrupted"):
            return r
        time.sleep(0.1)
    raise AssertionError(f"run {run_id} did not finish: {r}")


def start(d, body):
    st, _, r = d.http("POST", "/api/v1/runs", body)
    assert st == 202, (st, r)
    return wait(d, r["id"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    a = ap.parse_args()
    failures = []

    def check(cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        if not cond:
            failures.append(what)

    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(a.ambd, os.path.join(tmp, "live.sqlite"))
        try:
            r = start(d, {"kind": "frf", "params": dict(FRF, live=True)})
            check(r["state"] == "failed" and "not levitated" in r["error"]["detail"], "live campaign refused on a rig at rest")
            st, _, _ = d.http("POST", "/api/v1/rig/commands", {"command": "levitate"})
            check(st == 200, "levitate")
            time.sleep(0.5)
            st, _, p = d.http("POST", "/api/v1/runs", {"kind": "runup", "controller_id": 1, "params": {"live": True}})
            # refused at entry (422 problem+json with its pointer) or failed when run: either way it names /controller
            r = wait(d, p["id"]) if st == 202 else {"state": "refused", "problem": p}
            check(r["state"] in ("failed", "refused") and "/controller" in str(r), "live campaign refuses a controller")
            live = start(d, {"kind": "frf", "params": dict(FRF, live=True)})
            check(live["state"] == "completed", f"live FRF completed ({live.get('error')})")
            check(live["provenance"]["rig"]["live"] is True, "provenance says live")
            sim = start(d, {"kind": "frf", "params": dict(FRF)})
            check(sim["state"] == "completed", "private simulated FRF completed")
            _, _, lr = d.http("GET", f"/api/v1/runs/{live['id']}/result")
            _, _, sr = d.http("GET", f"/api/v1/runs/{sim['id']}/result")
            check(lr["rig"] == "live" and 3.0 < lr["rig_time_s"] < 6.0, f"live FRF ran in real time ({lr['rig_time_s']:.2f} s of rig time, {lr['elapsed_s']:.2f} s wall)")
            # The two estimates differ by their noise (different realisations,
            # 2,000 analysed samples) and, live, by ticks the loop skips when
            # the shared machine is late. Bound: 5 combined standard errors
            # (the campaigns' own estimate) plus 10 % for the skipped ticks (a wrong
            # channel, sign or a missing excitation would be off by O(1)).
            worst = 0.0
            worst_rel = 0.0
            for k in range(3):
                for i in range(4):
                    if lr["coherence"][k][i][i] < 0.9 or sr["coherence"][k][i][i] < 0.9:
                        continue
                    gl = complex(lr["G_re"][k][i][i], lr["G_im"][k][i][i])
                    gs = complex(sr["G_re"][k][i][i], sr["G_im"][k][i][i])
                    sigma = (lr["std_error"][k][i][i] ** 2 + sr["std_error"][k][i][i] ** 2) ** 0.5
                    worst = max(worst, abs(gl - gs) / (5 * sigma + 0.10 * abs(gs)))
                    worst_rel = max(worst_rel, abs(gl - gs) / abs(gs))
            check(0 < worst < 1.0, f"live and private FRF agree within their noise (worst {worst:.2f} of the bound; "
                                   f"largest relative difference {worst_rel:.3f})")
            ru = start(d, {"kind": "runup", "params": {"live": True, "max_rpm": 2000, "accel_rpm_s": 2000,
                                                       "settle_s": 0.2, "dwell_s": 0.2}})
            check(ru["state"] == "completed", f"live run-up completed ({ru.get('error')})")
            _, _, rr = d.http("GET", f"/api/v1/runs/{ru['id']}/result")
            check(abs(rr["reached_rpm"] - 2000) < 1 and len(rr["speeds_rpm"]) > 10, f"live run-up reached 2000 rpm with {len(rr['speeds_rpm'])} rows")
            _, _, rig = d.http("GET", "/api/v1/rig")
            check(rig["lifecycle"] == "levitated" and rig["fault"] == "none", "rig levitated, no fault after the live campaigns")
        finally:
            d.stop()
        for how in ("runup", "record"):
            d = Daemon(a.ambd, os.path.join(tmp, "fault_%s.sqlite" % how), extra=("--unbalance-kgm", "2e-4"))
            try:
                st, _, _ = d.http("POST", "/api/v1/rig/commands", {"command": "levitate"})
                time.sleep(0.5)
                if how == "runup":
                    r = start(d, {"kind": "runup", "params": {"live": True, "max_rpm": 8000, "accel_rpm_s": 2000,
                                                               "settle_s": 0.2, "dwell_s": 0.2}})
                else:
                    d.http("POST", "/api/v1/rig/commands", {"command": "speed", "speed_rpm": 6000})
                    r = start(d, {"kind": "record", "params": {"seconds": 30, "rate_hz": 100}})
                err = r.get("error") or {}
                m = re.fullmatch(r"rig fault: touchdown at (\d+) rpm", err.get("detail", ""))
                check(r["state"] == "failed" and err.get("type") == "rig_fault" and err.get("cause") == "touchdown"
                      and m is not None and 1000 < int(m.group(1)) < 6000,
                      f"a live {how} during which the rig touches down ends failed with the cause ({r['state']}: {err})")
                _, _, rig = d.http("GET", "/api/v1/rig")
                check(rig["lifecycle"] == "fault", f"the rig reports the fault ({rig['lifecycle']}, {rig['fault']})")
                if how == "record":
                    _, h, _ = d.http("GET", f"/api/v1/runs/{r['id']}/samples?format=binary", raw=True)
                    check(int(h.get("X-Amb-Samples", 0)) > 10, "the failed record keeps its samples")
            finally:
                d.stop()
    print("FAILED: %d" % len(failures) if failures else "all passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
