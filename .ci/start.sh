#!/usr/bin/env bash
# The main job. Until the daemon lands (issue: supervisory daemon), this runs
# the paper rig through the CLI: free-free modes (Table 1), the default PID's
# checks, the closed-loop Campbell diagram, and 5 s of the 10 kHz loop with
# PID + LQG2 at 3000 rpm with a disk unbalance.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/build.sh
BUILD=${BUILD_DIR:-build}
"$BUILD/rt/amb" modes --preset paper-rig --count 4
"$BUILD/rt/amb" design-pid
"$BUILD/rt/amb" campbell-cl --speeds 0:12000:61
"$BUILD/rt/amb" design-lqg --lqg LQG2 --out "$BUILD/lqg2.json"
"$BUILD/rt/amb" rig --controller "$BUILD/lqg2.json" --seconds 5 --speed-rpm 3000 --unbalance-kgm 1e-5
