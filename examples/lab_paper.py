#!/usr/bin/env python3
"""The paper's workflow from a lab script, over ambd's REST API (standard library only).

    python3 examples/lab_paper.py --url http://127.0.0.1:8080 --token TOKEN [--frf-count 800] [--seed 1]

Steps (Jeon, Ahn, Han, sections 2.3-5): design the PID; FRF campaign on the rig (the simulated rig's truth
differs from the nominal model: kx +12 %, ki -7 %, 150 us delay, 0.5 um sensor noise); validate the model
against it (kx, ki, delay); design LQG1 and LQG2 from the validated model; swap each onto the running rig
and back; unbalance run-ups with PID, PID + LQG1, PID + LQG2; print the Table 3 comparison with ratios to PID
as CSV -- the same table `amb paper --csv` writes for the same seed and FRF frequencies.
Exit status: 0 done; 1 a run it waited on ended failed, aborted or interrupted, or a request was refused (the
run's error or the problem+json is printed); 2 the rig reported a fault (checked after levitating, after every
swap, while waiting on runs and before printing the table).
"""
import argparse
import json
import sys
import time
import urllib.error
import urllib.request

RIG = {"kx_scale": 1.12, "ki_scale": 0.93, "delay_s": 150e-6, "noise_rms_m": 0.5e-6}
# The LQG settings `amb paper` uses on the validated model (Table 2's structure; see docs/PAPER_RIG.md).
LQG = {"LQG1": {"preset": "LQG1", "q_rest": 0.7, "qe_scale": 50.0},
       "LQG2": {"preset": "LQG2", "q_rest": 1.0, "qe_scale": 15.0}}


class ApiError(Exception):
    pass


class RigFault(Exception):
    pass


class Client:
    def __init__(self, url, token=None, verbose=True):
        self.url = url.rstrip("/")
        self.token = token
        self.verbose = verbose
        self.watch_rig = False  # once levitated: a fault ends the script
        self.rig_checked = 0.0

    def request(self, method, path, body=None, headers=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method)
        req.add_header("Accept", "application/json")
        if data is not None or method == "POST":  # every POST is JSON, bodyless ones too
            req.add_header("Content-Type", "application/json")
        if self.token:
            req.add_header("Authorization", "Bearer " + self.token)
        for k, v in (headers or {}).items():
            req.add_header(k, v)
        try:
            with urllib.request.urlopen(req, timeout=600) as r:
                text = r.read().decode()
                return r.status, dict(r.headers), (json.loads(text) if text else None)
        except urllib.error.HTTPError as e:
            text = e.read().decode()
            try:
                problem = json.loads(text)
            except ValueError:
                problem = {"status": e.code, "detail": text}
            raise ApiError(f"{method} {path}: {e.code} {json.dumps(problem)}") from None

    def log(self, *a):
        if self.verbose:
            print(*a, file=sys.stderr, flush=True)

    def check_rig(self, when):
        """Raise RigFault when the rig is in fault (after levitating: the script expects it levitated)."""
        self.rig_checked = time.monotonic()
        _, _, rig = self.request("GET", "/api/v1/rig")
        if rig.get("lifecycle") == "fault" or rig.get("fault", "none") != "none":
            raise RigFault(f"rig fault {when}: lifecycle {rig.get('lifecycle')}, fault {rig.get('fault')}, "
                           f"faults {rig.get('faults')}, speed {rig.get('speed_rpm', 0):.0f} rpm")
        return rig

    def run(self, kind, params, **refs):
        """Start a run, follow its progress, return (run, result)."""
        body = {"kind": kind, "params": params}
        body.update(refs)
        status, headers, run = self.request("POST", "/api/v1/runs", body)
        location = headers.get("Location") or f"/api/v1/runs/{run['id']}"
        last = None
        while True:
            _, _, run = self.request("GET", location)
            p = run.get("progress") or {}
            note = f"{kind} {run['state']} {100 * (p.get('fraction') or 0):.0f}%"
            if note != last:
                eta = p.get("eta_s")
                self.log(note + (f" eta {eta:.0f} s" if isinstance(eta, (int, float)) else ""))
                last = note
            if run["state"] in ("completed", "failed", "aborted", "interrupted"):
                break
            if self.watch_rig and time.monotonic() - self.rig_checked > 1.0:
                self.check_rig(f"while {kind} run {run['id']} was {run['state']}")
            time.sleep(0.2)
        if run["state"] != "completed":
            raise ApiError(f"run {run['id']} ({kind}) {run['state']}: {run.get('error')}")
        _, _, result = self.request("GET", location + "/result")
        return run, result


def fmt(x):
    return "" if x is None else f"{x:f}"


def table3_csv(rows):
    lines = ["controller,plane,low_um,first_um,first_rpm,second_um,second_rpm,low_ratio,first_ratio,second_ratio"]
    for r in rows:
        lines.append(",".join([r["controller"], r["plane"], fmt(r["low_um"]), fmt(r["first_um"]), fmt(r["first_rpm"]),
                               fmt(r["second_um"]), fmt(r["second_rpm"]), fmt(r["low_ratio"]),
                               fmt(r["first_ratio"]), fmt(r["second_ratio"])]))
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--token", default=None, help="operator token (ambd token create --role operator)")
    ap.add_argument("--frf-count", type=int, default=800, help="FRF frequencies from 0.9 to 721 Hz (paper: 800)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    c = Client(a.url, a.token, verbose=not a.quiet)
    rig = dict(RIG, seed=a.seed)
    try:
        _, health = c.request("GET", "/api/v1/health")[1:]
        c.log("ambd", health.get("version"), "rig", health.get("rig"))
        # The PID and the FRF campaign with it levitating the rotor.
        pid_run, _ = c.run("design-pid", {"preset": "paper-rig"})
        pid_id = pid_run["controller_id"]
        frf_run, frf = c.run("frf", {"preset": "paper-rig", "rig": rig, "threads": 0, "seed": a.seed,
                                     "frequencies": {"start_hz": 0.9, "stop_hz": 721, "count": a.frf_count}},
                             controller_id=pid_id)
        c.log(f"FRF: {len(frf['frequencies_hz'])} points, {frf['rig_time_s']:.0f} s of rig time")
        _, val = c.run("validation", {"preset": "paper-rig"}, frf_run_id=frf_run["id"])
        for p in val["parameters"]:
            c.log(f"  {p['name']}: {p['nominal']:.6g} -> {p['fitted']:.6g} +- {p['ci95']:.2g}")
        c.log(f"  error {val['error_before']['db']:.2f} dB / {val['error_before']['deg']:.2f} deg -> "
              f"{val['error_after']['db']:.3f} dB / {val['error_after']['deg']:.3f} deg")
        # LQG1 and LQG2 from the validated model.
        ctrl = {"PID": pid_id}
        for preset in ("LQG1", "LQG2"):
            run, _ = c.run("design-lqg", {"rotor": val["rotor"],
                                          "loop": {"computation_delay_samples": val["loop"]["computation_delay_samples"]},
                                          "lqg": LQG[preset]})
            ctrl[preset] = run["controller_id"]
        # Swap each onto the running rig (refused if it would be unstable), then back to the PID.
        c.request("POST", "/api/v1/rig/commands", {"command": "levitate"})
        time.sleep(0.5)
        c.check_rig("after levitating")
        c.watch_rig = True
        # ambd checks each on the running rig's model; zone C needs an explicit
        # override with a reason, which ambd logs. The paper flow's LQGs are
        # zone C by design (docs/PAPER_RIG.md), so this script says so.
        # "Back to the PID" is back to the rig's own safe PID, which every trip hands over to anyway.
        ctrl_live = dict(ctrl, PID=c.request("GET", "/api/v1/rig")[2]["active_controller"]["id"])
        for k in ("LQG1", "LQG2", "PID"):
            try:
                _, _, state = c.request("POST", f"/api/v1/controllers/{ctrl_live[k]}/activate", {})
            except ApiError as e:
                if '"overridable": true' not in str(e):
                    raise
                c.log(f"{k} needs an override: {e}")
                reason = f"lab_paper.py: {k} of the paper flow is ISO 14839-3 zone C by design (docs/PAPER_RIG.md)"
                _, _, state = c.request("POST", f"/api/v1/controllers/{ctrl_live[k]}/activate",
                                        {"override": {"reason": reason}})
            c.log(f"activated {k}: rig {state.get('lifecycle')}, active {state.get('active_controller')}")
            c.check_rig(f"after activating {k}")
        # Run-ups; Table 3 of the LQG runs read at the PID's resonances (the same modes).
        rows = []
        base = None
        resonances = None
        for k in ("PID", "LQG1", "LQG2"):
            params = {"preset": "paper-rig", "rig": rig}
            if resonances:
                params["table3_at_rpm"] = resonances
            _, r = c.run("runup", params, controller_id=ctrl[k])
            if k == "PID":
                resonances = r["resonances_rpm"]
                base = r["table3"]["rows"]
            for p, row in enumerate(r["table3"]["rows"]):
                row = dict(row, controller=k)
                for f in ("low", "first", "second"):
                    a_, b_ = row[f + "_um"], base[p][f + "_um"]
                    row[f + "_ratio"] = a_ / b_ if isinstance(a_, (int, float)) and isinstance(b_, (int, float)) and b_ > 0 else None
                rows.append(row)
        c.check_rig("at the end")
        sys.stdout.write(table3_csv(rows))
        return 0
    except ApiError as e:
        print(str(e), file=sys.stderr)
        return 1
    except RigFault as e:
        print(str(e), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
