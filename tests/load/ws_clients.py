#!/usr/bin/env python3
"""N WebSocket clients streaming telemetry from ambd for a while; samples the
daemon's RSS (VmRSS of --pid) every second and prints a JSON summary:
messages received, per-client rate, RSS at start / middle / end."""
import argparse
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from ambd_client import WebSocket  # noqa: E402


def rss_kib(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--host", default="127.0.0.1")
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--clients", type=int, default=50)
    ap.add_argument("--hz", type=float, default=30)
    ap.add_argument("--seconds", type=float, default=60)
    a = ap.parse_args()
    counts = [0] * a.clients
    stop = threading.Event()

    def client(i):
        ws = WebSocket(a.host, a.port, "/api/v1/stream", timeout=30)
        ws.recv_json()
        ws.send_json({"type": "subscribe", "telemetry_hz": a.hz, "events": True})
        while not stop.is_set():
            m = ws.recv()
            if m is None:
                break
            counts[i] += 1
        ws.close()

    threads = [threading.Thread(target=client, args=(i,), daemon=True) for i in range(a.clients)]
    rss0 = rss_kib(a.pid)
    for t in threads:
        t.start()
    samples = []
    t0 = time.monotonic()
    while time.monotonic() - t0 < a.seconds:
        time.sleep(1)
        samples.append(rss_kib(a.pid))
    stop.set()
    total = sum(counts)
    n = len(samples)
    print(json.dumps({"clients": a.clients, "telemetry_hz": a.hz, "seconds": a.seconds, "messages": total,
                      "msgs_per_client_per_s": total / a.clients / a.seconds,
                      "rss_kib": {"before": rss0, "after_10s": samples[min(9, n - 1)], "middle": samples[n // 2],
                                  "end": samples[-1], "max": max(samples)}}))


if __name__ == "__main__":
    main()
