#!/usr/bin/env bash
# Installs the Debian 12 packages the project builds and tests with.
# Idempotent and non-interactive; needs root (or sudo) only when something is missing.
set -euo pipefail
PKGS=(build-essential cmake pkg-config gfortran
      libeigen3-dev libboost1.81-dev nlohmann-json3-dev libvalijson-dev libsqlite3-dev
      libsundials-dev libslicot-dev liblapack-dev libblas-dev libsodium-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      python3 clang libclang-rt-14-dev wrk   # daemon: integration tests, fuzzing, load
      chromium                               # dashboard browser tests (with npm playwright-core)
      slurm-wlm munge)                       # slurm.sweep: a single-node cluster (tests/slurm/)
# Node.js (>= 20: playwright-core) runs the browser tests; the machine image has Node 20. Debian 12's
# own nodejs is 18, installed here only as a last resort (tests/browser/run.sh then says why it stops).
command -v node >/dev/null 2>&1 || PKGS+=(nodejs npm)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then exit 0; fi
echo "installing: ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
