#!/usr/bin/env bash
# The main job. Until the daemon lands (issue: supervisory daemon), this is
# the model CLI on the paper-rig preset: free-free modes, then the Campbell
# diagram of the rotor on its supports.
set -euo pipefail
cd "$(dirname "$0")/.."
bash .ci/build.sh
BUILD=${BUILD_DIR:-build}
"$BUILD/rt/amb" modes --preset paper-rig --count 4
"$BUILD/rt/amb" campbell --preset paper-rig --boundary supported --speeds 0:10000:21 --branches 6
