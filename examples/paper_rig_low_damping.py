#!/usr/bin/env python3
"""How lightly can a zone-A-C PID leave the 1st bending mode? (issue 19, docs/PAPER_RIG.md)

LQG1's Table 3 ratio at the 1st resonance is bounded below by the PID's own damping of that mode:
at the PID's resonance speed the PID response is about 1 / (2 zeta_1) times the quasi-static one, and
the LQG's response there is at least the quasi-static one (more when it moves the mode rather than
damping it). So below 10 % needs zeta_1 of the order of 0.03-0.05. This (1+1) evolution strategy
minimises zeta_1 of the 1st forward critical speed (`amb campbell-cl`) subject to the Fig. 9 criteria
of examples/paper_rig_search.py (three forward criticals below 10,000 rpm, the 1st within 3,000 +- 8 %
rpm with the disk moving most, the bearing pair within 9 %) and a stable `amb design-pid` loop whose
ISO 14839-3 sensitivity peak stays below --peak-limit (4.95: zone C at most).

Free: the PID gains, roll-off and AMB 2 ratios and the sensor offsets, as in paper_rig_search.py;
with --phase-filter also a general second-order section (`"type": "biquad"`, rt/control/biquad.hpp)
on every axis, started as the identity (zeros on the poles at 50 Hz), with its pole and zero
frequencies (20-400 Hz) and dampings free.

Usage (build/cli/amb must exist; AMB=... for another build):
  python3 examples/paper_rig_low_damping.py --seed 7 --steps 300 [--phase-filter] [--start JSON]
The default start is candidate A of docs/PAPER_RIG.md. Prints each improvement and the best.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import paper_rig_search as S  # noqa: E402  (the same CLI calls, request and criteria helpers)

CANDIDATE_A = {"kp": 6610.6235, "ki": 37054.4303, "kd": 5.4872, "cutoff_hz": 1723.67, "kp2_ratio": 1.10734,
               "kd2_ratio": 1.69815, "offset1_m": -0.00038, "offset2_m": -0.02756}


def request(base, c):
    req = S.request_for(base, c)
    if "fp" in c:
        for p in req["pid"]:
            p["filters"] = [{"type": "biquad", "frequency_hz": c["fp"], "damping": c["zp"],
                             "zero_frequency_hz": c["fz"], "zero_damping": c["zz"]}]
    return req


def evaluate(base, c, peak_limit):
    """(objective, numbers): 3 zeta_1 plus each criterion's violation."""
    req, out = request(base, c), {"params": c}
    chk = S.amb(["design-pid"], req)["checks"]
    if not chk["stable"]:
        return 100.0 + 1e3 * (chk["max_pole_modulus"] - 1.0), out
    out["peak"] = max(s["peak"] for s in chk["sensitivity"])
    p = 10.0 * max(0.0, out["peak"] - peak_limit)
    camp = S.amb(["campbell-cl"], req)["campbell"]
    fwd = S.forward_criticals(camp)
    out["forward_criticals_rpm"] = [round(s["speed_rpm"]) for s in fwd]
    if not fwd:
        return p + 30.0, out
    out["zeta"] = S.critical_zetas(camp, fwd)
    a = fwd[0]["plane_amplitude"]
    out["first_plane_amplitude"] = a
    p += 10.0 * max(0.0, abs(fwd[0]["speed_rpm"] / 3000.0 - 1.0) - 0.08)
    p += 10.0 * max(0.0, max(a[0], a[2]) - a[1] + 0.02)
    if len(fwd) != 3:
        p += 5.0 * abs(len(fwd) - 3)
    else:
        p += 10.0 * max(0.0, abs(fwd[2]["speed_rpm"] / fwd[1]["speed_rpm"] - 1.0) - 0.09)
    return p + 3.0 * out["zeta"][0], out


def perturb(rng, c):
    """paper_rig_search's step, then the filter's, then wider ki (and, without a filter, kd) jumps
    (the order of the draws is the record's: docs/PAPER_RIG.md quotes seeds)."""
    n = S.perturb(rng, c)
    if "fp" in c:
        for k in ("fp", "fz"):
            n[k] = min(max(c[k] * math.exp(rng.gauss(0.0, 0.08)), 20.0), 400.0)
        for k in ("zp", "zz"):
            n[k] = min(max(c[k] * math.exp(rng.gauss(0.0, 0.15)), 0.02), 2.0)
    if rng.random() < 0.3:
        n["ki"] = c["ki"] * math.exp(rng.gauss(0.0, 0.4))
    if "fp" not in c and rng.random() < 0.3:
        n["kd"] = c["kd"] * math.exp(rng.gauss(0.0, 0.2))
    return n


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--peak-limit", type=float, default=4.95)
    ap.add_argument("--phase-filter", action="store_true")
    ap.add_argument("--start", help="JSON parameters to start from (default: candidate A)")
    args = ap.parse_args()
    base = json.loads(subprocess.run([S.AMB, "preset", "--preset", "paper-rig"], capture_output=True, text=True,
                                     check=True).stdout)
    rng = random.Random(args.seed)
    best_c = json.loads(args.start) if args.start else dict(CANDIDATE_A)
    if args.phase_filter and "fp" not in best_c:
        best_c.update(fp=50.0, zp=0.3, fz=50.0, zz=0.3)
    best = evaluate(base, best_c, args.peak_limit)
    print("start", round(best[0], 4), json.dumps(best[1]), flush=True)
    for i in range(args.steps):
        c = perturb(rng, best_c)
        try:
            r = evaluate(base, c, args.peak_limit)
        except RuntimeError:
            continue
        if r[0] < best[0]:
            best, best_c = r, c
            print(i, round(r[0], 4), json.dumps(r[1]), flush=True)
    print("best", json.dumps(best[1]))


if __name__ == "__main__":
    main()
