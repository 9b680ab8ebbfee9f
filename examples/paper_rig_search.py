#!/usr/bin/env python3
"""Seeded search for a paper-rig recalibration that shows the paper's Fig. 9 and Fig. 13 (issue 19).

Free parameters (everything else is the paper-rig preset, so Table 1 -- the free-free frequencies,
which the sensor positions and the PID do not touch -- stays exact):
  - sensor offset of each AMB from its actuator centre, within +-40 mm (negative = outboard, towards
    the shaft end nearer that AMB);
  - the PID per AMB: kp, ki, kd and the derivative roll-off, drawn log-uniformly in the ranges below,
    AMB 2's kp and kd as a ratio of AMB 1's (the coupling at z = 0 breaks the symmetry, so equal
    gains need not give the closest bearing pair).

Criteria, measured with the CLI exactly as a user would (`amb design-pid`, `amb campbell-cl`,
`amb runup` with the designed PID file), in stages so the cheap checks reject first:
  1. design-pid: the discrete loop with the delayed plant is stable, ISO 14839-3 zone A or B on every
     channel;
  2. campbell-cl (0-12,000 rpm, 121 speeds): three forward critical speeds below 10,000 rpm; the first in
     3,000 +- 10 % rpm and a 1st bending mode (the mode's orbit at the disk larger than at either AMB
     plane, `plane_amplitude`); the 2nd and 3rd within 10 % of each other;
  3. runup (the default plan: 1e-5 kg m at the disk, to 10,000 rpm): two resonances; at the first the
     disk's amplitude above both AMB planes', at the second the disk's the smallest.

Phase 2 (--refine N): a (1+1) evolution strategy from the best phase-1 candidate, N seeded
log-normal perturbations (10 % on gains, 3 mm on offsets, AMB 2 ratios widened to 0.5-2), minimising
a penalty that is the sum of each criterion's violation (0 when all are met; `penalty` below).

--start '{"kp": ...}' starts phase 2 from the given parameters instead (with --samples 0: phase 2 only).

--residual-unbalance: the run-ups carry, besides 3e-6 kg m at the disk, the AMB rotors' residual unbalance
(rho x the disk's at each AMB actuator, AMB 2 at phase2_deg to AMB 1): rho (0.2-8) and phase2_deg are then
free parameters too. --truth adds the daemon's simulated truth (kx +12 %, ki -7 %, 1.5-sample delay) to
stage 1: the PID must stay stable there in zone C or better. --lqg adds stage 4: LQG1 and LQG2 designed
with Table 2's weights (`amb design-lqg --lqg`), stable and zone C or better, their run-ups read at the
PID's resonances (table3_at_rpm): LQG1 below 10 % of PID at the 1st resonance at every plane and growing
at the AMB planes at the 2nd; LQG2 below 20 % at the 1st and 50 % at the AMB planes at the 2nd; the
900 rpm response raised at two planes or more by each. --notch adds a measurement notch to the PID on every
axis (rt/control/biquad.hpp), its frequency (35-70 Hz, around the 1st bending), pole damping and depth free:
the PID then leaves the 1st bending mode to the LQG, as the paper's PID does. Each candidate also records the damping ratio of
the closed-loop critical speeds (the Campbell branch's zeta there).

Usage: build/cli/amb must exist.
  python3 examples/paper_rig_search.py --samples 400 --seed 19 --refine 120 --out /tmp/search.json
Each candidate is written with all its numbers and the first criterion it misses; the best ones
(most criteria met, then closest first critical to 3,000 rpm) are printed at the end.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
AMB = os.environ.get("AMB", os.path.join(ROOT, "build", "cli", "amb"))  # AMB=... to use another build

RANGES = {  # log-uniform unless noted
    "kp": (4.0e3, 2.0e4),          # A/m
    "ki": (2.0e4, 2.0e5),          # A/(m s)
    "kd": (2.0, 30.0),             # A s/m
    "cutoff_hz": (800.0, 4000.0),  # derivative roll-off
    "kp2_ratio": (0.7, 1.4),       # AMB 2 / AMB 1
    "kd2_ratio": (0.7, 1.4),
}
MAX_OFFSET_M = 0.040
OPTIONS = {"residual": False, "truth": False, "lqg": False, "notch": False}
NOTCH = {"notch_hz": (35.0, 70.0), "notch_zeta": (0.05, 0.6), "notch_db": (2.0, 30.0)}  # --notch, log-uniform
DISK_ME_KG_M = 3e-6  # with --residual-unbalance; the response is linear in it, the criteria are ratios
TRUTH = {"kx_scale": 1.12, "ki_scale": 0.93, "delay_samples": 1.5}


def amb(args, request):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(request, f)
        path = f.name
    try:
        p = subprocess.run([AMB] + args + ["--request", path], capture_output=True, text=True)
    finally:
        os.unlink(path)
    if p.returncode not in (0, 5):
        raise RuntimeError(f"amb {' '.join(args)} failed ({p.returncode}): {p.stderr.strip()}")
    return json.loads(p.stdout)


def log_uniform(rng, lo, hi):
    return math.exp(rng.uniform(math.log(lo), math.log(hi)))


def draw(rng):
    c = {k: log_uniform(rng, *v) for k, v in RANGES.items()}
    c["offset1_m"] = rng.uniform(-MAX_OFFSET_M, MAX_OFFSET_M)
    c["offset2_m"] = rng.uniform(-MAX_OFFSET_M, MAX_OFFSET_M)
    if OPTIONS["notch"]:
        c["notch_hz"] = log_uniform(rng, *NOTCH["notch_hz"])
        c["notch_zeta"] = log_uniform(rng, *NOTCH["notch_zeta"])
        c["notch_db"] = log_uniform(rng, *NOTCH["notch_db"])
    if OPTIONS["residual"]:
        c["rho"] = log_uniform(rng, 0.2, 8.0)
        c["phase2_deg"] = rng.choice([0.0, 180.0])
    return c


def runup_unbalance(rotor, c):
    """The run-up's unbalance list (--residual-unbalance), or None for the default (1e-5 at the disk)."""
    if "rho" not in c:
        return None
    a1, a2 = rotor["ambs"]
    me = DISK_ME_KG_M
    return [{"position_m": rotor["disks"][0]["position_m"], "mass_eccentricity_kg_m": me},
            {"position_m": a1["actuator_position_m"], "mass_eccentricity_kg_m": me * c["rho"]},
            {"position_m": a2["actuator_position_m"], "mass_eccentricity_kg_m": me * c["rho"],
             "phase_deg": c["phase2_deg"]}]


def runup_request(req, controller, c, at_rpm=None):
    r = {"rotor": req["rotor"], "controller": controller}
    unb = runup_unbalance(req["rotor"], c)
    if unb:
        r["unbalance"] = unb
    if at_rpm:
        r["table3_at_rpm"] = at_rpm
    return r


def truth_checks(req):
    """design-pid's checks of the PID on the daemon's simulated truth."""
    truth = json.loads(json.dumps(req))
    for a in truth["rotor"]["ambs"]:
        a.pop("magnet", None)
        a["kx_n_m"] = 48980.0 * TRUTH["kx_scale"]  # docs/PAPER_RIG.md: kx = 48.98 kN/m, ki = 19.59 N/A
        a["ki_n_a"] = 19.59 * TRUTH["ki_scale"]
    truth["loop"] = {"computation_delay_samples": TRUTH["delay_samples"]}
    return amb(["design-pid"], truth)["checks"]


def critical_zetas(camp, criticals):
    out = []
    for cs in criticals:
        b = camp["branches"][cs["branch"]]
        i = min(range(len(camp["speeds_rpm"])), key=lambda k: abs(camp["speeds_rpm"][k] - cs["speed_rpm"]))
        out.append(b["zeta"][i])
    return out


def request_for(base_rotor, c):
    rotor = json.loads(json.dumps(base_rotor))
    a1, a2 = rotor["ambs"]
    # Outboard = towards the nearer shaft end: AMB 1 sits near z = 0, AMB 2 near z = L.
    a1["sensor_position_m"] = a1["actuator_position_m"] + c["offset1_m"]
    a2["sensor_position_m"] = a2["actuator_position_m"] - c["offset2_m"]
    pid1 = {"kp": c["kp"], "ki": c["ki"], "kd": c["kd"], "derivative_cutoff_hz": c["cutoff_hz"], "output_limit": 2.0}
    if "notch_hz" in c:  # --notch: the same measurement notch on every axis
        pid1["filters"] = [{"type": "notch", "frequency_hz": c["notch_hz"], "damping": c["notch_zeta"],
                            "depth_db": c["notch_db"]}]
    pid2 = dict(pid1, kp=c["kp"] * c["kp2_ratio"], kd=c["kd"] * c["kd2_ratio"])
    return {"rotor": rotor, "pid": [pid1, pid2]}


def forward_criticals(camp):
    return [s for s in camp["critical_speeds"] if s["whirl"] == "forward" and s["speed_rpm"] < 10000.0]


def evaluate(base_rotor, c):
    """Numbers of one candidate and the first criterion it misses (None: all met)."""
    req = request_for(base_rotor, c)
    out = {"params": c}
    pid = amb(["design-pid"], req)
    chk = pid["checks"]
    out["stable"] = chk["stable"]
    out["max_pole_modulus"] = chk["max_pole_modulus"]
    out["sensitivity"] = [(s["peak"], s["freq_hz"], s["zone"]) for s in chk["sensitivity"]]
    out["zone"] = chk["iso14839_zone"]
    if not chk["stable"]:
        return out, "PID unstable", 0
    if chk["iso14839_zone"] not in ("A", "B"):
        return out, f"PID zone {chk['iso14839_zone']}", 1
    if OPTIONS["truth"]:
        t = truth_checks(req)
        out["truth_stable"], out["truth_zone"] = t["stable"], t["iso14839_zone"]
        out["truth_sensitivity"] = max(x["peak"] for x in t["sensitivity"]) if t["stable"] else None
        if not t["stable"]:
            return out, "PID unstable on the simulated truth", 1
        if t["iso14839_zone"] == "D":  # judged last, so that the search sees the other criteria too
            out["truth_miss"] = "PID in zone D on the simulated truth"
    camp = amb(["campbell-cl"], req)["campbell"]
    fwd = forward_criticals(camp)
    out["forward_criticals"] = [(s["speed_rpm"], s.get("plane_amplitude")) for s in fwd]
    out["critical_zeta"] = critical_zetas(camp, fwd)
    if len(fwd) != 3:
        return out, f"{len(fwd)} forward criticals below 10,000 rpm", 2
    first, second, third = fwd
    if abs(first["speed_rpm"] / 3000.0 - 1.0) > 0.10:
        return out, f"1st critical at {first['speed_rpm']:.0f} rpm", 3
    amb1, disk, amb2 = first["plane_amplitude"]
    if not (disk > amb1 and disk > amb2):
        return out, "1st critical is not the 1st bending (disk moves less than an AMB plane)", 4
    if abs(third["speed_rpm"] / second["speed_rpm"] - 1.0) > 0.10:
        return out, f"bearing pair {second['speed_rpm']:.0f} / {third['speed_rpm']:.0f} rpm more than 10 % apart", 5
    run = amb(["runup"], runup_request(req, pid, c))
    rows = {r["plane"]: r for r in run["table3"]["rows"]}
    out["resonances_rpm"] = run["resonances_rpm"]
    total = [sum(v) for v in zip(*(run["planes"][k]["amp_um"] for k in ("amb1", "disk", "amb2")))]
    i1 = max(range(len(total)), key=lambda i: total[i] if run["speeds_rpm"][i] < 4500.0 else -1.0)
    lowest, ratio = total[i1], 0.0
    for v in total[i1:]:  # highest rise above the lowest point before it
        lowest = min(lowest, v)
        ratio = max(ratio, v / lowest if lowest > 0 else 0.0)
    out["second_hump_ratio"] = ratio
    out["table3"] = run["table3"]["rows"]
    if len(run["resonances_rpm"]) < 2 or rows["disk"]["second_um"] is None:
        return out, f"run-up shows {len(run['resonances_rpm'])} resonance(s)", 6
    if not (rows["disk"]["first_um"] > rows["amb1"]["first_um"] and rows["disk"]["first_um"] > rows["amb2"]["first_um"]):
        return out, "disk does not move most at the 1st run-up peak", 7
    if not (rows["disk"]["second_um"] < rows["amb1"]["second_um"] and rows["disk"]["second_um"] < rows["amb2"]["second_um"]):
        return out, "disk does not move least at the 2nd run-up peak", 8
    if OPTIONS["lqg"]:
        miss = lqg_stage(req, c, run, out)
        if miss:
            return out, miss, 9
        return out, out.get("truth_miss"), 10
    return out, out.get("truth_miss"), 9


LQG_CRITERIA = {"LQG1": (0.10, "grow"), "LQG2": (0.20, 0.50)}  # 1st-resonance bound; AMB planes at the 2nd


def lqg_stage(req, c, pid_run, out):
    """Stage 4 (--lqg): LQG1 and LQG2 with Table 2's weights; the first criterion missed, or None."""
    R = {r["plane"]: r for r in pid_run["table3"]["rows"]}
    misses = []
    for name, (first_max, second) in LQG_CRITERIA.items():
        lq = amb(["design-lqg", "--lqg", name], req)
        ck = lq["checks"]
        out[name] = {"stable": ck["stable"], "zone": ck["iso14839_zone"], "max_pole_modulus": ck["max_pole_modulus"]}
        if not ck["stable"] or ck["iso14839_zone"] == "D":
            misses.append(f"{name} {'unstable' if not ck['stable'] else 'zone D'}")
            continue
        try:
            run = amb(["runup"], runup_request(req, lq, c, pid_run["resonances_rpm"][:2]))
        except RuntimeError as e:  # e.g. a touchdown fault
            misses.append(f"{name} run-up: {e}")
            continue
        L = {r["plane"]: r for r in run["table3"]["rows"]}
        ratios = {p: [(L[p][k] or 0.0) / R[p][k] if R[p][k] else None for k in ("low_um", "first_um", "second_um")]
                  for p in R}
        out[name]["ratios_low_first_second"] = ratios
        if any(r[1] is None or r[1] >= first_max for r in ratios.values()):
            misses.append(f"{name} 1st resonance not below {first_max:.0%} of PID at every plane")
        amb_second = [ratios[p][2] for p in ("amb1", "amb2")]
        if second == "grow" and not all(x is not None and x > 1.0 for x in amb_second):
            misses.append(f"{name} 2nd resonance does not grow at the AMB planes")
        if second != "grow" and not all(x is not None and x < second for x in amb_second):
            misses.append(f"{name} 2nd resonance not below {second:.0%} of PID at the AMB planes")
        if sum(1 for r in ratios.values() if r[0] > 1.0) < 2:
            misses.append(f"{name} 900 rpm response raised at fewer than two planes")
    return "; ".join(misses) or None


def penalty(out, stage):
    """Sum of the criteria's violations of an evaluated candidate (0: all met)."""
    if "max_pole_modulus" not in out:
        return 1e3
    p = 0.0
    if not out["stable"]:
        return 100.0 + 1e3 * (out["max_pole_modulus"] - 1.0)
    peak = max(s[0] for s in out["sensitivity"])
    p += 10.0 * max(0.0, peak - 3.99)
    if out.get("truth_stable") is False:
        return p + 100.0
    p += 5.0 * max(0.0, (out.get("truth_sensitivity") or 0.0) - 4.95)
    fc = out.get("forward_criticals")
    if fc is None:
        return p + 50.0
    if len(fc) != 3:
        return p + 20.0 * abs(len(fc) - 3) + 10.0
    (f1, a1), (f2, _), (f3, _) = fc
    p += 10.0 * max(0.0, abs(f1 / 3000.0 - 1.0) - 0.09)
    p += 10.0 * max(0.0, max(a1[0], a1[2]) - a1[1] + 0.02)
    p += 10.0 * max(0.0, abs(f3 / f2 - 1.0) - 0.09)
    if "table3" not in out:
        return p + (5.0 if p == 0 else 0.0)
    rows = {r["plane"]: r for r in out["table3"]}
    if rows["disk"]["second_um"] is None:
        # How far the summed run-up curve is from a second peak: the highest
        # point after the valley that follows the 1st resonance, over that
        # valley. The run-up counts a peak when it stands 30 % of its height
        # above the valley (RunupConfig::min_prominence), a ratio of 1/0.7 =
        # 1.43; 1.45 asked for margin.
        return p + 1.0 + max(0.0, 1.45 - out.get("second_hump_ratio", 0.0))
    d1, d2 = rows["disk"]["first_um"], rows["disk"]["second_um"]
    p += max(0.0, max(rows["amb1"]["first_um"], rows["amb2"]["first_um"]) / d1 - 0.98)
    p += max(0.0, d2 / min(rows["amb1"]["second_um"], rows["amb2"]["second_um"]) - 0.98)
    return p + lqg_penalty(out)


def lqg_penalty(out):
    """Stage 4's violations, in log ratios (0 without --lqg or when all are met)."""
    p = 0.0
    for name, (first_max, second) in LQG_CRITERIA.items():
        if name not in out:
            continue
        d = out[name]
        if not d["stable"] or d["zone"] == "D":
            p += 5.0 + 1e3 * max(0.0, d["max_pole_modulus"] - 1.0)
            continue
        ratios = d.get("ratios_low_first_second")
        if ratios is None:
            p += 5.0
            continue
        for plane, (low, first, sec) in ratios.items():
            p += max(0.0, math.log(max(first or 1e-9, 1e-9) / (0.95 * first_max)))
            if plane != "disk":
                bound = 1.05 / max(sec or 1e-9, 1e-9) if second == "grow" else max(sec or 1e-9, 1e-9) / (0.95 * second)
                p += max(0.0, math.log(bound))
        p += 0.3 * max(0, 2 - sum(1 for r in ratios.values() if r[0] > 1.0))
    return p


def perturb(rng, c):
    n = dict(c)
    for k in ("kp", "ki", "kd", "cutoff_hz", "kp2_ratio", "kd2_ratio"):
        n[k] = c[k] * math.exp(rng.gauss(0.0, 0.10))
    n["kp2_ratio"] = min(max(n["kp2_ratio"], 0.5), 2.0)
    n["kd2_ratio"] = min(max(n["kd2_ratio"], 0.5), 2.0)
    for k in ("offset1_m", "offset2_m"):
        n[k] = min(max(c[k] + rng.gauss(0.0, 0.003), -MAX_OFFSET_M), MAX_OFFSET_M)
    n["cutoff_hz"] = min(n["cutoff_hz"], 3100.0)  # Tustin needs it below 1 / (pi Ts) = 3183 Hz
    for k in ("notch_hz", "notch_zeta", "notch_db"):
        if k in c:
            n[k] = min(max(c[k] * math.exp(rng.gauss(0.0, 0.10)), NOTCH[k][0] / 2), NOTCH[k][1] * 2)
    if "rho" in c:
        n["rho"] = min(max(c["rho"] * math.exp(rng.gauss(0.0, 0.15)), 0.05), 20.0)
        n["phase2_deg"] = c["phase2_deg"] + rng.gauss(0.0, 15.0)
    return n


def run_one(base_rotor, c):
    try:
        out, miss, stage = evaluate(base_rotor, c)
    except RuntimeError as e:
        out, miss, stage = {"params": c}, str(e), -1
    out["misses"], out["criteria_met"] = miss, stage
    out["penalty"] = penalty(out, stage)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--out", default="paper_rig_search.json")
    ap.add_argument("--refine", type=int, default=0)
    ap.add_argument("--start", help="JSON params to start the refinement from instead of the best sample")
    ap.add_argument("--residual-unbalance", action="store_true", help="the AMB rotors' residual unbalance too")
    ap.add_argument("--truth", action="store_true", help="stage 1 on the daemon's simulated truth too")
    ap.add_argument("--lqg", action="store_true", help="stage 4: LQG1 / LQG2 with Table 2's weights")
    ap.add_argument("--notch", action="store_true", help="a measurement notch in the PID (frequency, damping, depth free)")
    args = ap.parse_args()
    OPTIONS.update(residual=args.residual_unbalance, truth=args.truth, lqg=args.lqg, notch=args.notch)
    base_rotor = json.loads(subprocess.run([AMB, "preset", "--preset", "paper-rig"], capture_output=True,
                                           text=True, check=True).stdout)
    rng = random.Random(args.seed)
    results, refined = [], []

    def save():
        with open(args.out, "w") as f:
            json.dump({"seed": args.seed, "samples": args.samples, "ranges": RANGES, "max_offset_m": MAX_OFFSET_M,
                       "results": results, "refined": refined}, f, indent=1)

    for i in range(args.samples):
        out = run_one(base_rotor, draw(rng))
        results.append(out)
        print(f"{i:4d} stage {out['criteria_met']} pen {out['penalty']:.3f} {out['misses'] or 'ALL MET'}",
              file=sys.stderr, flush=True)
        save()
    if args.refine > 0 and (results or args.start):
        if args.start:
            best = run_one(base_rotor, json.loads(args.start))
            refined.append(best)
        else:
            best = min(results, key=lambda r: r["penalty"])
        for i in range(args.refine):
            if best["penalty"] == 0.0:
                break
            out = run_one(base_rotor, perturb(rng, best["params"]))
            refined.append(out)
            if out["penalty"] < best["penalty"]:
                best = out
            print(f"refine {i:4d} pen {out['penalty']:.3f} best {best['penalty']:.3f} {out['misses'] or 'ALL MET'}",
                  file=sys.stderr, flush=True)
            save()
        results.extend(refined)

    def first_rpm(r):
        fc = r.get("forward_criticals") or [(1e9, None)]
        return abs(fc[0][0] - 3000.0)

    best = sorted(results, key=lambda r: (r["penalty"], -r["criteria_met"], first_rpm(r)))[:5]
    print(json.dumps(best, indent=1))


if __name__ == "__main__":
    main()
