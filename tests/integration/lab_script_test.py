#!/usr/bin/env python3
"""examples/lab_paper.py against a real ambd (with authentication on): it must
run the paper's workflow over REST and print the same Table 3 CSV that
`amb paper --csv` writes for the same seed and FRF frequencies (the two run the
same functions on the same deterministic simulated rig, so the match is
exact, character for character).

And it must not exit 0 when things went wrong (issue 12: it did while the rig
was in fault): a run it waits on that ends aborted makes it exit 1 with the
run's state; a rig that faults makes it exit 2 with the fault. The fault is
forced with the daemon's simulated rig: --sim-rig with the magnets' negative
stiffness kx three times the nominal one, which the safe PID cannot hold, so
the rotor touches down as soon as the script levitates it (the script's own
campaigns bring their own rig truth and are not affected)."""
import argparse
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(__file__))
from ambd_client import Daemon  # noqa: E402

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


LAB = os.path.join(SRC, "examples", "lab_paper.py")


def lab(url, *args):
    return subprocess.Popen([sys.executable, LAB, "--url", url, *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def exits_1_when_a_run_it_waits_on_is_aborted(ambd, tmp):
    d = Daemon(ambd, os.path.join(tmp, "abort.sqlite"))
    try:
        p = lab(d.url, "--frf-count", "800")
        frf = None
        deadline = time.monotonic() + 300
        while frf is None and time.monotonic() < deadline and p.poll() is None:
            items = d.http("GET", "/api/v1/runs?state=running")[2]["items"]
            frf = next((r["id"] for r in items if r["kind"] == "frf"), None)
            time.sleep(0.1)
        assert frf is not None, "the lab script's FRF run never ran"
        st, _, _ = d.http("POST", "/api/v1/runs/%d/abort" % frf, headers={"Content-Type": "application/json"})
        assert st == 202, st
        out, err = p.communicate(timeout=120)
        print("aborted run: exit %d, %s" % (p.returncode, err.strip().splitlines()[-1]))
        return p.returncode == 1 and ("run %d (frf) aborted" % frf) in err and out == ""
    finally:
        d.stop()


def exits_2_when_the_rig_faults(ambd, tmp):
    d = Daemon(ambd, os.path.join(tmp, "fault.sqlite"),
               extra=("--sim-rig", '{"kx_scale": 3.0, "ki_scale": 0.93, "delay_s": 1.5e-4, "noise_rms_m": 5e-7}'))
    try:
        p = lab(d.url, "--frf-count", "12")
        out, err = p.communicate(timeout=600)
        print("rig fault: exit %d, %s" % (p.returncode, err.strip().splitlines()[-1]))
        return p.returncode == 2 and "rig fault " in err and out == ""
    finally:
        d.stop()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ap.add_argument("--amb", required=True)
    ap.add_argument("--frf-count", type=int, default=12)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = os.path.join(tmp, "lab.sqlite")
        token = subprocess.run([a.ambd, "token", "create", "--role", "operator", "--db", db],
                               check=True, capture_output=True, text=True).stdout.strip().splitlines()[-1].strip()
        d = Daemon(a.ambd, db, extra=("--auth",))
        try:
            lab = subprocess.run([sys.executable, os.path.join(SRC, "examples", "lab_paper.py"), "--url", d.url,
                                  "--token", token, "--frf-count", str(a.frf_count), "--seed", "1"],
                                 capture_output=True, text=True, timeout=600)
        finally:
            d.stop()
        if lab.returncode != 0:
            print(lab.stderr)
            print("FAIL: lab script exit status", lab.returncode)
            return 1
        csv = os.path.join(tmp, "cli.csv")
        cli = subprocess.run([a.amb, "paper", "--frequencies", f"0.9:721:{a.frf_count}", "--seed", "1", "--csv", csv,
                              "--out", os.path.join(tmp, "paper.json")], capture_output=True, text=True, timeout=600)
        if cli.returncode != 0:
            print(cli.stderr)
            print("FAIL: amb paper exit status", cli.returncode)
            return 1
        expected = open(csv).read()
        print(lab.stdout)
        if lab.stdout != expected:
            print("FAIL: the lab script's Table 3 differs from amb paper's:\n" + expected)
            return 1
        print("OK: lab script and amb paper print the same Table 3 (%d lines)" % len(expected.splitlines()))
        if not exits_1_when_a_run_it_waits_on_is_aborted(a.ambd, tmp):
            print("FAIL: the lab script did not exit 1 on an aborted run")
            return 1
        if not exits_2_when_the_rig_faults(a.ambd, tmp):
            print("FAIL: the lab script did not exit 2 on a rig fault")
            return 1
        print("OK: the lab script exits 1 on an aborted run and 2 on a rig fault")
        return 0


if __name__ == "__main__":
    sys.exit(main())
