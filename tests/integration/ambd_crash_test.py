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

An interrupted run's record tells the truth: finished_at stays empty (nobody
saw it finish; it is not the restart time), its ETA is null, and
last_heartbeat_at (its last sign of life) lies between its start and the
kill. Then an FRF campaign killed half way is resumed (POST
/runs/{id}/resume): the new run keeps the committed points and ends with
the FRF an uninterrupted run of the same request gives, point for point;
validation accepts the interrupted run's committed points (a partial FRF,
said so in its result) and refuses a run with too few.
"""
import json
import argparse
import os
import shutil
import sqlite3
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ambd_client import Daemon, wait_until  # noqa: E402

JSON = {"Content-Type": "application/json"}  # on every POST, bodyless ones too
# A campaign of 40 points at the paper's record length on one thread: long enough to kill in the middle.
# lanes 1: one rig per point, so points commit one by one (the batched default commits 8 at a time).
RESUMABLE = {"kind": "frf", "params": {"frequencies": {"start_hz": 5, "stop_hz": 500, "count": 40}, "threads": 1, "lanes": 1,
                                       "seed": 2, "include_nominal_model": False}}


def utc_now():
    t = time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(t)) + ".%03dZ" % (int(t * 1000) % 1000)


def check_interrupted(d, rid, killed_at):
    """The record of a run a kill -9 interrupted."""
    st, _, r = d.http("GET", "/api/v1/runs/%d" % rid)
    assert st == 200 and r["state"] == "interrupted", (rid, r)
    assert r["finished_at"] is None, ("finished_at of an interrupted run", r)
    assert r["progress"]["eta_s"] is None, ("ETA of an interrupted run", r)
    hb = r["last_heartbeat_at"]
    assert hb is not None and r["started_at"] <= hb <= killed_at, (r["started_at"], hb, killed_at)
    assert "last heartbeat at " + hb in r["error"]["detail"], r["error"]
    listed = [x for x in d.http("GET", "/api/v1/runs?state=interrupted&limit=500")[2]["items"] if x["id"] == rid]
    assert listed and listed[0]["progress"]["eta_s"] is None and listed[0]["finished_at"] is None, listed


def points_of(d, rid):
    return [p["row"] for p in d.http("GET", "/api/v1/runs/%d/points?limit=500" % rid)[2]["items"]]


def wait_done(d, rid, timeout=300):
    return wait_until(lambda: (lambda r: r if r["state"] not in ("queued", "running") else None)(
        d.http("GET", "/api/v1/runs/%d" % rid)[2]), timeout, 0.1)


def resume_and_validate(ambd, db, short_runs):
    """Kill an FRF campaign half way, resume it, compare with an uninterrupted one; validate on its points,
    and refuse validation on the shortest of the interrupted FRF runs of the loops."""
    d = Daemon(ambd, db)
    few_points_run = min(short_runs, key=lambda rid: len(points_of(d, rid)))
    st, _, r = d.http("POST", "/api/v1/runs", RESUMABLE)
    assert st == 202, r
    cut = r["id"]
    wait_until(lambda: len(points_of(d, cut)) >= 10, 120, 0.01)
    d.stop("kill")
    killed_at = utc_now()
    d = Daemon(ambd, db)
    try:
        check_interrupted(d, cut, killed_at)
        kept = points_of(d, cut)  # what was committed, perhaps a point more than seen
        assert 10 <= len(kept) < 40, len(kept)
        st, h, r = d.http("POST", "/api/v1/runs/%d/resume" % cut, headers=JSON)
        assert st == 202 and h["Location"] == "/api/v1/runs/%d" % r["id"], (st, r)
        resumed = wait_done(d, r["id"])
        assert resumed["state"] == "completed", resumed
        assert resumed["resumed_from_run_id"] == cut, resumed
        st, _, r = d.http("POST", "/api/v1/runs", RESUMABLE)
        whole = wait_done(d, r["id"])
        assert whole["state"] == "completed", whole
        rows = points_of(d, resumed["id"])
        assert rows[:len(kept)] == kept, "the kept points changed"
        assert rows == points_of(d, whole["id"]), "resumed and uninterrupted campaigns differ point by point"
        a = d.http("GET", "/api/v1/runs/%d/result" % resumed["id"])[2]
        b = d.http("GET", "/api/v1/runs/%d/result" % whole["id"])[2]
        for k in ("frequencies_hz", "G_re", "G_im", "coherence", "std_error", "max_abs_y_um", "ticks"):
            assert a[k] == b[k], k
        assert a["resumed"]["points_kept"] == len(kept), a["resumed"]
        # Validation on the interrupted run's committed points: a partial FRF, and it says so.
        st, _, r = d.http("POST", "/api/v1/runs", {"kind": "validation", "frf_run_id": cut})
        assert st == 202, r
        v = wait_done(d, r["id"])
        assert v["state"] == "completed", v
        res = d.http("GET", "/api/v1/runs/%d/result" % v["id"])[2]["measured_frf"]
        assert res["partial"] is True and res["points"] == len(kept) and res["state"] == "interrupted", res
        st, _, p = d.http("POST", "/api/v1/runs", {"kind": "validation", "frf_run_id": few_points_run})
        assert st == 409 and p["pointer"] == "/frf_run_id" and p["points"] < p["min_points"], (st, p)
        return len(kept)
    finally:
        d.stop()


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
    killed = {}  # run id -> UTC time of the kill
    frf_runs = []
    total_points = total_events = 0
    kinds = {}
    try:
        for loop in range(a.loops):
            d = Daemon(a.ambd, db)
            # the runs killed in the previous loops read interrupted, with an honest record
            for rid in seen:
                check_interrupted(d, rid, killed[rid])
            # Odd loops: an frf campaign (the registry's point-emitting rig-time kind), when registered.
            use_frf = loop % 2 == 1 and frf_registered(d)
            if use_frf:
                body = {"kind": "frf", "params": {"frequencies": {"start_hz": 5, "stop_hz": 500, "count": 400}, "lanes": 1}}
            else:
                body = {"kind": "record", "params": {"seconds": 600, "rate_hz": 200, "chunk_s": 0.05}}
            st, _, r = d.http("POST", "/api/v1/runs", body)
            assert st == 202, r
            rid = r["id"]
            kinds[body["kind"]] = kinds.get(body["kind"], 0) + 1
            if use_frf:
                frf_runs.append(rid)
            want = (2 + loop % 3) if use_frf else (3 + loop % 5)
            pts = wait_until(lambda: (lambda p: p if len(p["items"]) >= want else None)(
                d.http("GET", "/api/v1/runs/%d/points?limit=500" % rid)[2]), 20)
            seen[rid] = [(p["seq"], p["row"]) for p in pts["items"]]
            d.stop("kill")
            killed[rid] = utc_now()  # after the process is gone: no heartbeat can be later
            assert d.proc.returncode == -9, d.proc.returncode
            con = sqlite3.connect(db)
            assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
            rows = dict(con.execute("SELECT seq, row FROM run_points WHERE run_id = ?", (rid,)).fetchall())
            for seq, row in seen[rid]:
                assert seq in rows and json.loads(rows[seq]) == row, ("lost or changed point", rid, seq)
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
                check_interrupted(d, rid, killed[rid])
        finally:
            d.stop()
        resumed_points = resume_and_validate(a.ambd, db, frf_runs) if frf_runs else 0
        con = sqlite3.connect(db)
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        con.close()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("crash safety: %d kill -9 loops (%s), %d committed points and %d run events intact; an FRF killed "
          "after %d points resumed to the uninterrupted result; %.1f s"
          % (a.loops, ", ".join("%s x%d" % kv for kv in sorted(kinds.items())), total_points, total_events,
             resumed_points, time.monotonic() - t0))


if __name__ == "__main__":
    main()
