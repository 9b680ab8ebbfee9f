#!/usr/bin/env bash
# The whole test suite: build, then every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/build.sh
BUILD=${BUILD_DIR:-build}
cd "$BUILD"
ctest --output-on-failure -j "${JOBS:-$(nproc)}" --timeout 900
