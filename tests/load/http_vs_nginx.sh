#!/usr/bin/env bash
# ambd's HTTP path against Debian's nginx serving the same bytes as static
# files, in the same run (issue 14; docs/PERFORMANCE.md "HTTP against nginx").
# Not part of ctest: AMB_LOAD=1 bash tests/load/http_vs_nginx.sh [BUILD_DIR]
#
# 1. ambd on a free loopback port, the live rig levitated at 10 kHz in real
#    time; the bodies of GET /api/v1/health and GET /api/v1/rig are saved and
#    nginx (2 workers, access log off) serves them from a temporary root.
# 2. LOAD_REPEAT (3) rounds, each: the RT overruns over LOAD_SECONDS (10) with
#    no HTTP load, then wrk -t2 -c50 -dLOAD_SECONDS on nginx and on ambd for
#    each path, alternating which goes first, with the overruns during each
#    ambd interval.
# 3. Medians over the rounds and the ratios ambd / nginx (the issue asks for at
#    least 0.80 on /health and 0.60 on /rig), and overruns under load against
#    idle. Each process is stopped by its PID.
set -euo pipefail
if [ "${AMB_LOAD:-0}" != "1" ]; then echo "set AMB_LOAD=1 to run the HTTP comparison"; exit 77; fi
command -v wrk > /dev/null || { echo "wrk is not installed (apt-get install -y wrk)"; exit 1; }
NGINX=$(command -v nginx || echo /usr/sbin/nginx)
[ -x "$NGINX" ] || { echo "nginx is not installed (apt-get install -y nginx)"; exit 1; }
SRC=$(cd "$(dirname "$0")/../.." && pwd)
BUILD=${1:-$SRC/build}
AMBD=$BUILD/daemon/ambd
LOAD_SECONDS=${LOAD_SECONDS:-10}
REPEAT=${LOAD_REPEAT:-3}
TMP=$(mktemp -d)
PID="" NPID=""
cleanup() {
  [ -n "$PID" ] && kill "$PID" 2> /dev/null || true
  [ -n "$NPID" ] && kill "$NPID" 2> /dev/null || true
  wait 2> /dev/null || true
  rm -rf "$TMP"
}
trap cleanup EXIT
"$AMBD" --port 0 --db "$TMP/ambd.sqlite" --levitate --watchdog-overruns 100000 > "$TMP/out" 2> "$TMP/err" &
PID=$!
for _ in $(seq 100); do grep -q "listening" "$TMP/out" 2> /dev/null && break; sleep 0.1; done
grep -q listening "$TMP/out" || { cat "$TMP/err"; exit 1; }
URL=$(python3 -c "import json;print(json.load(open('$TMP/out'))['listening'])")
sleep 2
mkdir -p "$TMP/www/api/v1" "$TMP/logs"
curl -sf "$URL/api/v1/health" > "$TMP/www/api/v1/health"
curl -sf "$URL/api/v1/rig" > "$TMP/www/api/v1/rig"
chmod 711 "$TMP" && chmod -R a+rX "$TMP/www"  # nginx workers run as www-data
NPORT=$(python3 -c "import socket;s=socket.socket();s.bind(('127.0.0.1',0));print(s.getsockname()[1])")
cat > "$TMP/nginx.conf" << EOF
worker_processes 2;
pid $TMP/nginx.pid;
error_log $TMP/logs/error.log;
events { worker_connections 1024; }
http {
  access_log off;
  default_type application/json;
  sendfile on;
  tcp_nopush on;
  keepalive_requests 1000000;
  client_body_temp_path $TMP/logs;
  proxy_temp_path $TMP/logs;
  fastcgi_temp_path $TMP/logs;
  uwsgi_temp_path $TMP/logs;
  scgi_temp_path $TMP/logs;
  server { listen 127.0.0.1:$NPORT; root $TMP/www; }
}
EOF
"$NGINX" -p "$TMP" -c "$TMP/nginx.conf" -g "daemon off;" 2> "$TMP/logs/stderr" &
NPID=$!
for _ in $(seq 50); do curl -sf "http://127.0.0.1:$NPORT/api/v1/health" > /dev/null && break; sleep 0.1; done
curl -s "http://127.0.0.1:$NPORT/api/v1/health" > "$TMP/check"
cmp -s "$TMP/check" "$TMP/www/api/v1/health" ||
  { echo "nginx does not serve the saved body"; cat "$TMP/logs/stderr" "$TMP/logs/error.log" "$TMP/check"; exit 1; }

overruns() { curl -s "$URL/api/v1/rig" | python3 -c "import json,sys;print(json.load(sys.stdin)['rt']['overruns'])"; }
rps() { wrk -t2 -c50 -d"${LOAD_SECONDS}s" "$1" | awk '/Requests\/sec/ {print $2}'; }
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(date -u +%F)"
echo "bytes: /health $(wc -c < "$TMP/www/api/v1/health"), /rig $(wc -c < "$TMP/www/api/v1/rig")"
: > "$TMP/results"
for rep in $(seq "$REPEAT"); do
  o0=$(overruns); sleep "$LOAD_SECONDS"; o1=$(overruns)
  echo "round $rep idle: overruns $((o1 - o0)), load $(cut -d' ' -f1 /proc/loadavg)"
  echo "idle $((o1 - o0))" >> "$TMP/results"
  for path in /api/v1/health /api/v1/rig; do
    order="nginx ambd"
    [ $((rep % 2)) -eq 0 ] && order="ambd nginx"
    for who in $order; do
      if [ "$who" = nginx ]; then
        r=$(rps "http://127.0.0.1:$NPORT$path")
        echo "round $rep nginx $path: $r req/s"
        echo "nginx $path $r" >> "$TMP/results"
      else
        o0=$(overruns); r=$(rps "$URL$path"); o1=$(overruns)
        echo "round $rep ambd  $path: $r req/s, overruns $((o1 - o0)), load $(cut -d' ' -f1 /proc/loadavg)"
        echo "ambd $path $r $((o1 - o0))" >> "$TMP/results"
      fi
    done
  done
done
python3 - "$TMP/results" << 'EOF'
import statistics, sys
rows = [l.split() for l in open(sys.argv[1])]
med = lambda v: statistics.median(v)
idle = med([float(r[1]) for r in rows if r[0] == "idle"])
for path, need in (("/api/v1/health", 0.80), ("/api/v1/rig", 0.60)):
    n = med([float(r[2]) for r in rows if r[0] == "nginx" and r[1] == path])
    a = med([float(r[2]) for r in rows if r[0] == "ambd" and r[1] == path])
    o = med([float(r[3]) for r in rows if r[0] == "ambd" and r[1] == path])
    print(f"{path}: nginx {n:.0f} req/s, ambd {a:.0f} req/s, ratio {a / n:.3f} (issue: >= {need}); "
          f"RT overruns per interval {o:.0f} under load vs {idle:.0f} idle (medians)")
EOF
