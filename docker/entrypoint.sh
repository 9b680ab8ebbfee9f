#!/bin/sh
# The image's entry point.
#   serve [ambd flags...]       ambd on 0.0.0.0:8080 with the simulated rig, SQLite in /data. Binding beyond
#                               loopback needs authentication: an operator token is created on first start
#                               and printed once (or set AMB_OPERATOR_TOKEN_FILE to where it is written).
#   campaign FILE [OUT]         run one campaign file {"kind": ..., "params": {...}} headless with `amb run`,
#                               write the result JSON to OUT (default /data/result.json), exit with its status
#                               (0 done, 2 bad input, 3 numerical failure, 4 rig fault).
#   amb ... | ambd ...          the CLIs themselves.
set -eu
DATA=${AMB_DATA:-/data}
SHARE=/usr/local/share/amb
cmd=${1:-serve}
[ $# -gt 0 ] && shift
case "$cmd" in
  serve)
    mkdir -p "$DATA"
    if [ ! -f "$DATA/.operator-token" ]; then
      ambd token create --role operator --db "$DATA/ambd.sqlite" > "$DATA/.operator-token"
      chmod 600 "$DATA/.operator-token"
      echo "operator token (stored hashed; kept in $DATA/.operator-token):"
      cat "$DATA/.operator-token"
    fi
    exec ambd --bind 0.0.0.0 --port "${AMB_PORT:-8080}" --auth --db "$DATA/ambd.sqlite" --web "$SHARE/web" "$@"
    ;;
  campaign)
    [ $# -ge 1 ] || { echo "usage: campaign FILE [OUT]" >&2; exit 2; }
    out=${2:-$DATA/result.json}
    exec amb run --request "$1" --out "$out" --progress
    ;;
  amb|ambd)
    exec "$cmd" "$@"
    ;;
  *)
    echo "unknown command '$cmd' (serve | campaign FILE [OUT] | amb ... | ambd ...)" >&2
    exit 2
    ;;
esac
