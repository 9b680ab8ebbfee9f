#!/usr/bin/env python3
"""Crash safety of ambd: kill -9 during a rig-time run that commits rows,
restart, check. Repeated --loops times on one database.

Each loop: start ambd on the database, start a `record` run (rig-time; it
commits one sample chunk + one point row every 50 ms, and the run manager a
heartbeat event every 100 ms), wait until rows are committed, read them over
HTTP, kill -9 the daemon, then check with sqlite3 directly that
PRAGMA integrity_check is ok and every row seen over HTTP is still there,
unchanged; restart and check the run reads `interrupted`. Odd loops use the
registry's `frf` campaign instead (one point row per frequency) when it is
registered.
"""
import argparse
import os
import shutil
import sqlite3
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, wait_until  # noqa: E402


def frf_registered(d):
    st, _, r = d.http("POST", "/api/v1/runs", {"kind": "frf", "params": {"__probe__": 1}})
    return not (st == 422 and r.get("pointer") == "/kind")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ambd", required=True)
    ap.add_argument("--loops", type=int, default=20)
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="ambd_crash_")
    db = os.path.join(tmp, "ambd.sqlite")
    t0 = time.monotonic()
    seen = {}  # run id -> list of (seq, row text) seen over HTTP before the kill
    total_points = total_events = 0
    kinds = {}
    try:
        for loop in range(a.loops):
            d = Daemon(a.ambd, db)
            # the run killed in the previous loop reads interrupted
            for rid in seen:
                st, _, r = d.http("GET", "/api/v1/runs/%d" % rid)
                assert st == 200 and r["state"] == "interrupted", (rid, r)
            # Odd loops: an frf campaign (the registry's point-emitting rig-time kind), when registered.
            use_frf = loop % 2 == 1 and frf_registered(d)
            if use_frf:
                body = {"kind": "frf", "params": {"frequencies": {"start_hz": 5, "stop_hz": 500, "count": 400}}}
            else:
                body = {"kind": "record", "params": {"seconds": 600, "rate_hz": 200, "chunk_s": 0.05}}
            st, _, r = d.http("POST", "/api/v1/runs", body)
            assert st == 202, r
            rid = r["id"]
            kinds[body["kind"]] = kinds.get(body["kind"], 0) + 1
            want = (2 + loop % 3) if use_frf else (3 + loop % 5)
            pts = wait_until(lambda: (lambda p: p if len(p["items"]) >= want else None)(
                d.http("GET", "/api/v1/runs/%d/points?limit=500" % rid)[2]), 20)
            seen[rid] = [(p["seq"], p["row"]) for p in pts["items"]]
            d.stop("kill")
            assert d.proc.returncode == -9, d.proc.returncode
            con = sqlite3.connect(db)
            assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            import json as _json
            rows = dict(con.execute("SELECT seq, row FROM run_points WHERE run_id = ?", (rid,)).fetchall())
            for seq, row in seen[rid]:
                assert seq in rows and _json.loads(rows[seq]) == row, ("lost or changed point", rid, seq)
            assert sorted(rows) == list(range(len(rows))), "points are not contiguous"
            if not use_frf:
                chunks = con.execute("SELECT count(*) FROM sample_chunks WHERE run_id = ?", (rid,)).fetchone()[0]
                assert chunks >= len(seen[rid])
            events = con.execute("SELECT count(*) FROM run_events WHERE run_id = ?", (rid,)).fetchone()[0]
            state = con.execute("SELECT state FROM runs WHERE id = ?", (rid,)).fetchone()[0]
            assert state == "running", state
            con.close()
            total_points += len(rows)
            total_events += events
        d = Daemon(a.ambd, db)
        try:
            for rid in seen:
                assert d.http("GET", "/api/v1/runs/%d" % rid)[2]["state"] == "interrupted"
        finally:
            d.stop()
        con = sqlite3.connect(db)
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        con.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("crash safety: %d kill -9 loops (%s), %d committed points and %d run events intact, %.1f s"
          % (a.loops, ", ".join("%s x%d" % kv for kv in sorted(kinds.items())), total_points, total_events,
             time.monotonic() - t0))


if __name__ == "__main__":
    main()
