#!/usr/bin/env bash
# Builds the ambd libFuzzer targets with clang (-fsanitize=fuzzer,address) in
# their own build directory and runs each for AMB_FUZZ_SECONDS (default 20)
# from the seed corpus in tests/fuzz/corpus/ (copied: the checked-in corpus is
# not modified). Prints the executions of each target and the total.
#
# The targets compile only the pure request path (daemon/api/http_types,
# csv, limits, edge_policy, daemon/stream/ws_protocol, app/codec/schema.cpp and the
# embedded schemas), so the build needs no other library and takes well under
# two minutes.
#
#   bash tests/fuzz/run.sh            build + run
#   bash tests/fuzz/run.sh --ctest    as a ctest test: skipped (77) unless AMB_FUZZ=1
set -euo pipefail
SRC=$(cd "$(dirname "$0")/../.." && pwd)
if [ "${1:-}" = "--ctest" ] && [ "${AMB_FUZZ:-0}" != "1" ]; then
  echo "daemon.fuzz: set AMB_FUZZ=1 to build and run the fuzz targets"; exit 77
fi
CXX=${AMB_FUZZ_CXX:-clang++}
SECONDS_EACH=${AMB_FUZZ_SECONDS:-20}
OUT=${AMB_FUZZ_BUILD:-/tmp/amb-fuzz-build}
mkdir -p "$OUT/gen" "$OUT/obj"
cmake -DOUT="$OUT/gen/schemas.cpp" -DSCHEMA_DIR="$SRC/schema" -P "$SRC/cmake/embed_schemas.cmake"
FLAGS=(-std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address -I"$SRC")
COMMON=(daemon/api/http_types.cpp daemon/api/csv.cpp daemon/api/limits.cpp daemon/api/edge_policy.cpp
        daemon/stream/ws_protocol.cpp app/codec/schema.cpp)
start=$(date +%s)
objs=()
pids=()
for f in "${COMMON[@]}"; do
  o="$OUT/obj/$(echo "$f" | tr / _).o"
  if [ ! -f "$o" ] || [ "$SRC/$f" -nt "$o" ]; then "$CXX" "${FLAGS[@]}" -c "$SRC/$f" -o "$o" & pids+=($!); fi
  objs+=("$o")
done
if [ ! -f "$OUT/obj/schemas.o" ] || [ "$OUT/gen/schemas.cpp" -nt "$OUT/obj/schemas.o" ]; then
  "$CXX" "${FLAGS[@]}" -c "$OUT/gen/schemas.cpp" -o "$OUT/obj/schemas.o" & pids+=($!)
fi
for p in "${pids[@]}"; do wait "$p" || { echo "fuzz build failed"; exit 1; }; done
objs+=("$OUT/obj/schemas.o")
for t in request_body_fuzz ws_message_fuzz; do
  "$CXX" "${FLAGS[@]}" -fsanitize=fuzzer,address "$SRC/tests/fuzz/$t.cpp" "${objs[@]}" -o "$OUT/$t"
done
echo "fuzz build: $(( $(date +%s) - start )) s"
total=0
for pair in "request_body_fuzz body" "ws_message_fuzz ws"; do
  set -- $pair
  work="$OUT/corpus_$2"
  mkdir -p "$work"
  cp -n "$SRC/tests/fuzz/corpus/$2/"* "$work/" 2>/dev/null || true
  log="$OUT/$1.log"
  "$OUT/$1" -max_total_time="$SECONDS_EACH" -print_final_stats=1 -max_len=4096 -timeout=10 -artifact_prefix="$OUT/$1-" "$work" > "$log" 2>&1 || {
    tail -50 "$log"; echo "FUZZ FAILURE in $1 (log: $log)"; exit 1; }
  n=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  echo "$1: $n executions in ${SECONDS_EACH} s, corpus $(ls "$work" | wc -l) inputs"
  total=$((total + n))
done
echo "fuzz total: $total executions"
