#!/usr/bin/env bash
# The whole test suite: build, then every test through ctest -- unit, CLI,
# daemon integration (real ambd on loopback), kill -9 crash loop, the lab
# script against ambd, the dashboard in headless chromium, and a short fuzz
# run (AMB_FUZZ_SECONDS per target, 10 s by default; AMB_FUZZ=0 skips it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/build.sh
BUILD=${BUILD_DIR:-build}
export AMB_FUZZ=${AMB_FUZZ:-1}
export AMB_FUZZ_SECONDS=${AMB_FUZZ_SECONDS:-10}
cd "$BUILD"
ctest --output-on-failure -j "${JOBS:-$(nproc)}" --timeout 900
