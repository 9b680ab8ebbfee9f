#!/usr/bin/env bash
# Builds docker/Dockerfile with podman (no Docker engine here) and runs the
# image's headless entry point -- the paper end to end on a short FRF
# campaign -- inside the image (podman mount + chroot, since podman run
# fails on these machines: rlimits). DESIGN.md section 6, with a container
# mount instead of an image mount (the latter is read-only).
# Needs root; installs podman and debootstrap. Prints the build and run times.
set -euo pipefail
cd "$(dirname "$0")/../.."
export DEBIAN_FRONTEND=noninteractive
command -v podman >/dev/null && command -v debootstrap >/dev/null || {
  apt-get update -qq && apt-get install -y -qq podman debootstrap >/dev/null; }
PODMAN=(podman --cgroup-manager=cgroupfs)
if ! "${PODMAN[@]}" image exists localhost/debian:bookworm; then
  root=$(mktemp -d)
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >/dev/null
  tar -C "$root" -c . | "${PODMAN[@]}" import - localhost/debian:bookworm
  rm -rf "$root"
fi
t0=$(date +%s)
"${PODMAN[@]}" build --isolation=chroot --build-arg BASE=localhost/debian:bookworm -t localhost/amb-sim -f docker/Dockerfile .
t1=$(date +%s)
# A container's mount is writable (an image mount is not): the job file and
# the result go there.
cid=$("${PODMAN[@]}" create localhost/amb-sim)
mnt=$("${PODMAN[@]}" mount "$cid")
trap '"${PODMAN[@]}" umount "$cid" >/dev/null || true; "${PODMAN[@]}" rm "$cid" >/dev/null || true' EXIT
mkdir -p "$mnt/job" "$mnt/data"
cat > "$mnt/job/paper.json" <<'JSON'
{"kind": "paper", "params": {"frf": {"frequencies": {"start_hz": 0.9, "stop_hz": 721, "count": 40}}}}
JSON
chroot "$mnt" /usr/local/bin/amb-entrypoint campaign /job/paper.json /data/paper.json
t2=$(date +%s)
python3 - "$mnt/data/paper.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
assert len(r["table3"]) == 9, r.keys()
print("table3 rows:", len(r["table3"]), "pattern:", r["paper_pattern"])
PY
echo "image build: $((t1 - t0)) s; paper end to end inside the image: $((t2 - t1)) s"
