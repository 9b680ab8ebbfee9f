#!/usr/bin/env bash
# Load figures of ambd (docs/PERFORMANCE.md, section "Daemon"). Not part of
# ctest by default: AMB_LOAD=1 bash tests/load/load.sh [BUILD_DIR]
#
# 1. ambd on a free loopback port, the live rig levitated at 10 kHz in real
#    time (SCHED_FIFO when permitted);
# 2. LOAD_REPEAT (3) times: RT overruns over LOAD_SECONDS (10) without HTTP
#    load, then wrk (2 threads, 50 connections) on GET /api/v1/health and on
#    GET /api/v1/rig, LOAD_SECONDS each: requests/s and the overruns during each;
# 3. 50 WebSocket clients at 30 Hz telemetry for WS_SECONDS: messages and the
#    daemon's RSS over time (memory growth).
set -euo pipefail
if [ "${AMB_LOAD:-0}" != "1" ]; then echo "set AMB_LOAD=1 to run the load test"; exit 77; fi
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$SRC/build}
AMBD=$BUILD/daemon/ambd
LOAD_SECONDS=${LOAD_SECONDS:-10}
WS_SECONDS=${WS_SECONDS:-60}
TMP=$(mktemp -d)
trap 'kill "$PID" 2>/dev/null || true; rm -rf "$TMP"' EXIT
"$AMBD" --port 0 --db "$TMP/ambd.sqlite" --levitate --watchdog-overruns 100000 > "$TMP/out" 2> "$TMP/err" &
PID=$!
for _ in $(seq 100); do grep -q "listening" "$TMP/out" 2>/dev/null && break; sleep 0.1; done
grep -q listening "$TMP/out" || { cat "$TMP/err"; exit 1; }
URL=$(python3 -c "import json,sys;print(json.load(open('$TMP/out'))['listening'])")
PORT=${URL##*:}
rt() { curl -s "$URL/api/v1/rig" | python3 -c "import json,sys;d=json.load(sys.stdin);r=d['rt'];print(r['overruns'],r['missed_periods'],r['ticks'],d['lifecycle'],r['policy']['summary'].replace(' ','_'),r['wake_latency_ns']['p99'],r['wake_latency_ns']['max'])"; }
sleep 2
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"
read -r o0 m0 t0 lc pol _ _ < <(rt); echo "rig: $lc, $pol"
REPEAT=${LOAD_REPEAT:-3}
for rep in $(seq "$REPEAT"); do
  read -r o0 m0 t0 _ _ _ _ < <(rt)
  sleep "$LOAD_SECONDS"
  read -r o1 m1 t1 _ _ p99 mx < <(rt)
  echo "idle #$rep ${LOAD_SECONDS}s: overruns $((o1 - o0)), missed periods $((m1 - m0)), ticks $((t1 - t0)), load $(cut -d' ' -f1 /proc/loadavg)"
  for path in /api/v1/health /api/v1/rig; do
    read -r o0 m0 t0 _ _ _ _ < <(rt)
    wrk -t2 -c50 -d"${LOAD_SECONDS}s" "$URL$path" > "$TMP/wrk" 2>&1
    read -r o1 m1 t1 _ _ p99 mx < <(rt)
    rps=$(grep 'Requests/sec' "$TMP/wrk" | awk '{print $2}')
    lat=$(grep -m1 'Latency' "$TMP/wrk" | awk '{print $2" avg, "$4" max"}')
    echo "wrk #$rep $path: $rps req/s (latency $lat); overruns $((o1 - o0)), missed periods $((m1 - m0)), ticks $((t1 - t0)), load $(cut -d' ' -f1 /proc/loadavg)"
  done
done
echo "wake latency since start p99/max: ${p99}/${mx} ns"
python3 "$SRC/tests/load/ws_clients.py" --port "$PORT" --pid "$PID" --clients 50 --hz 30 --seconds "$WS_SECONDS"
read -r o1 m1 t1 lc _ _ _ < <(rt)
echo "after: lifecycle $lc"
