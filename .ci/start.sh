#!/usr/bin/env bash
# The main job: ambd with the simulated paper rig, SQLite in ./ambd.sqlite, the
# dashboard on http://127.0.0.1:8080 (loopback only, so no token is needed;
# add --auth and create tokens with `ambd token create` for anything else).
# Extra arguments go to ambd (e.g. --levitate, --port 9090, --io udp --peer-port N).
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/deps.sh
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DAMB_WERROR=ON >/dev/null
cmake --build "$BUILD" -j "${JOBS:-$(nproc)}" --target ambd amb
echo "ambd: dashboard and API on http://127.0.0.1:${AMB_PORT:-8080} (Ctrl-C stops it)"
exec "$BUILD/daemon/ambd" --port "${AMB_PORT:-8080}" --db "${AMB_DB:-ambd.sqlite}" --web web "$@"
