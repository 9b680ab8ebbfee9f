#!/usr/bin/env bash
# Configures and builds everything (warnings are errors for project code).
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/deps.sh
BUILD=${BUILD_DIR:-build}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DAMB_WERROR=ON
cmake --build "$BUILD" -j "${JOBS:-$(nproc)}"
