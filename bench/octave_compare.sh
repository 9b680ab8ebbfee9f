#!/usr/bin/env bash
# Issue 14: the LQG design chain in GNU Octave (bench/octave_chain.m, a copy of the client's
# ../shared/bench/octave_chain.m) and in the project (BM_OctaveChain, bench/octave_chain_bench.cpp)
# on the same plants, in one run, one after the other; prints the Octave / project ratio of the
# median times and the accuracy of K and L against Octave's.
#   bench/octave_compare.sh [BUILD_DIR] [N_STATES ...]      (default build, 20 40 100 200)
# Needs octave-cli with the control package (apt-get install octave octave-control: a bench-only
# dependency, not in .ci) and build/bench/amb_bench.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${1:-$ROOT/build}
shift || true
SIZES=("$@")
[ ${#SIZES[@]} -gt 0 ] || SIZES=(20 40 100 200)
command -v octave-cli >/dev/null || { echo "octave-cli not found: apt-get install octave octave-control" >&2; exit 2; }
[ -x "$BUILD/bench/amb_bench" ] || { echo "$BUILD/bench/amb_bench not built" >&2; exit 2; }
OUT=$(mktemp -d /tmp/amb-octave.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
echo "# $(date -u +%FT%TZ) $(uname -n), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
# Octave with the BLAS Debian gives it (OpenBLAS, when installed, through its own directory, so the
# system's libblas.so.3 alternative -- netlib, what the project links -- stays as it is);
# OCTAVE_BLAS=netlib runs Octave on the project's BLAS instead.
OPENBLAS=/usr/lib/$(gcc -print-multiarch 2>/dev/null || echo x86_64-linux-gnu)/openblas-pthread
if [ "${OCTAVE_BLAS:-default}" != netlib ] && [ -e "$OPENBLAS/libblas.so.3" ]; then
  echo "# Octave on OpenBLAS ($OPENBLAS), the project on $(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3)"
  LD_LIBRARY_PATH=$OPENBLAS octave-cli "$ROOT/bench/octave_chain.m" "$OUT" "${SIZES[@]}"
else
  echo "# Octave and the project on $(readlink -f /usr/lib/x86_64-linux-gnu/libblas.so.3)"
  octave-cli "$ROOT/bench/octave_chain.m" "$OUT" "${SIZES[@]}"
fi
AMB_OCTAVE_DIR=$OUT "$BUILD/bench/amb_bench" --benchmark_filter='BM_OctaveChain' --benchmark_repetitions=5 \
  --benchmark_report_aggregates_only=true --benchmark_format=json > "$OUT/project.json"
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
rows = [b for b in json.load(open(os.path.join(out, "project.json")))["benchmarks"] if b.get("aggregate_name") == "median"]
print("K, L: relative Frobenius difference to Octave's lqr / lqe, and to Octave's Schur-method solution;")
print("res: relative Riccati residual (project; Octave's lqr / lqe, its Schur solution)")
print(f"{'states':>6} {'Octave ms':>10} {'project ms':>10} {'ratio':>6} {'K':>8} {'L':>8} {'K schur':>8} {'L schur':>8}"
      f" {'res K':>8} {'res L':>8} {'oct lqr':>8} {'oct lqe':>8} {'oct schur':>9}")
for b in rows:
    n = b["run_name"].split("/")[1]
    o = json.load(open(os.path.join(out, f"octave_{n}.json")))["riccati_residual"]
    oct_ms, ms = b["octave_median_ms"], b["real_time"]
    print(f"{n:>6} {oct_ms:10.2f} {ms:10.2f} {oct_ms / ms:6.1f} {b['K_rel_err']:8.1e} {b['L_rel_err']:8.1e}"
          f" {b['K_schur_rel_err']:8.1e} {b['L_schur_rel_err']:8.1e} {b['K_residual']:8.1e} {b['L_residual']:8.1e}"
          f" {o['lqr']:8.1e} {o['lqe']:8.1e} {max(o['schur_k'], o['schur_l']):9.1e}")
PY
