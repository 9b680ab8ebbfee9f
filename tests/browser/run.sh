#!/usr/bin/env bash
# Browser tests of the dashboard (web/) against a real ambd in simulation; used by CI.
# Needs Debian's chromium (installed here when missing) and node >= 20. npm is for tests only: playwright-core
# is pinned in package-lock.json. Exits non-zero when any test fails.
# AMB_AMBD: the daemon binary (default build/daemon/ambd).
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ ! -x /usr/bin/chromium ] && [ -z "${AMB_CHROMIUM:-}" ]; then
  echo "tests/browser: chromium missing; installing the Debian package" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null \
    || { DEBIAN_FRONTEND=noninteractive $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends chromium >/dev/null; }
fi
node_major=$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)
if [ "$node_major" -lt 20 ]; then
  echo "tests/browser: Node.js >= 20 is needed (playwright-core 1.66); found $(node --version 2>/dev/null || echo none)" >&2
  exit 1
fi
# node_modules already matching the lock: nothing to fetch (offline-safe). Otherwise a clean `npm ci`,
# from npm's cache when it can.
installed_ok() {
  node -e '
    const lock = require("./package-lock.json").packages;
    for (const [k, v] of Object.entries(lock)) {
      if (!k.startsWith("node_modules/")) continue;
      const have = require("./" + k + "/package.json").version;
      if (have !== v.version) { console.error(k + " " + have + " != " + v.version); process.exit(1); }
    }' 2>/dev/null
}
if ! installed_ok; then
  npm ci --prefer-offline --no-audit --no-fund --loglevel=error
fi
mkdir -p tests/browser/out
node --test --test-concurrency=1 tests/browser/
