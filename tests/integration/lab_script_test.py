#!/usr/bin/env python3
"""examples/lab_paper.py against a real ambd (with authentication on): it must
run the paper's workflow over REST and print the same Table 3 CSV that
`amb paper --csv` writes for the same seed and FRF frequencies (the two run the
same functions on the same deterministic simulated rig, so the match is
exact, character for character)."""
import argparse
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(__file__))
from ambd_client import Daemon  # noqa: E402

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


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
        return 0


if __name__ == "__main__":
    sys.exit(main())
