#!/usr/bin/env python3
"""README.md's curl block, run as pasted against a fresh ambd.

The block (the ```sh fence under "## The API (curl)") is extracted, its base
URL replaced by the daemon's (a free loopback port, a fresh database) and run
by bash in a temporary directory. Every curl call reports its status on
stderr (a wrapper adds -w; the block itself is unchanged), and the test
asserts: the block exits 0; every request was answered 2xx (the activation
may also be refused with a 409 problem: both are the documented answer);
every POST sent Content-Type: application/json (the wrapper checks the
arguments); the runs it started are, in creation order, the design (completed
with a controller), the run-up, the FRF and the validation (completed) and
the last FRF (aborted); the run-up CSV it saved has rows.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon  # noqa: E402

SRC = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))

# curl as the block calls it, plus a status line on stderr per request and a
# refusal of any POST that does not say it is JSON.
WRAPPER = r'''
curl() {
  local a post=0 json=0
  for a in "$@"; do
    [ "$a" = POST ] && post=1
    [ "$a" = "Content-Type: application/json" ] && json=1
  done
  if [ $post = 1 ] && [ $json = 0 ]; then echo "POST WITHOUT JSON CONTENT-TYPE: $*" >&2; return 99; fi
  command curl -w '%{stderr}HTTP %{http_code} %{method} %{url_effective}\n' "$@"
}
set -e
'''


def curl_block(readme):
    text = open(readme).read()
    section = text[text.index("## The API (curl)"):]
    m = re.search(r"```sh\n(.*?)```", section, re.S)
    assert m, "no ```sh block under '## The API (curl)'"
    return m.group(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    a = ap.parse_args()
    block = curl_block(os.path.join(SRC, "README.md"))
    assert "http://127.0.0.1:8080" in block
    failures = []

    def check(cond, what):
        print(("ok   " if cond else "FAIL ") + what)
        if not cond:
            failures.append(what)

    with tempfile.TemporaryDirectory() as tmp:
        d = Daemon(a.ambd, os.path.join(tmp, "readme.sqlite"))
        try:
            script = WRAPPER + block.replace("http://127.0.0.1:8080", d.url)
            p = subprocess.run(["bash", "-c", script], cwd=tmp, capture_output=True, text=True, timeout=900)
            print(p.stdout[-3000:])
            check(p.returncode == 0, f"the block exits 0 (status {p.returncode}; stderr tail: {p.stderr[-1500:]})")
            calls = re.findall(r"^HTTP (\d{3}) (\w+) (\S+)$", p.stderr, re.M)
            check(len(calls) >= 15, f"{len(calls)} requests made")
            check("WITHOUT JSON" not in p.stderr, "every POST says Content-Type: application/json")
            for code, method, url in calls:
                ok = code.startswith("2") or (code == "409" and url.endswith("/activate"))
                check(ok, f"{method} {url} -> {code}")
            _, _, runs = d.http("GET", "/api/v1/runs?limit=500")
            got = [(r["kind"], r["state"]) for r in reversed(runs["items"])]
            want = [("design-lqg", "completed"), ("runup", "completed"), ("frf", "completed"),
                    ("validation", "completed"), ("frf", "aborted")]
            check(got == want, f"runs in creation order {got}")
            check(all(r.get("finished_at") for r in runs["items"]), "every run has finished")
            csv = open(os.path.join(tmp, "runup.csv")).read().splitlines() if os.path.exists(
                os.path.join(tmp, "runup.csv")) else []
            check(len(csv) > 10 and "speed_rpm" in csv[0], f"runup.csv has a header and {len(csv) - 1} rows")
        finally:
            d.stop()
    print("FAILED: %d" % len(failures) if failures else "all passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
