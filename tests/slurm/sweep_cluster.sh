#!/usr/bin/env bash
# slurm.sweep (issue 17): a sweep on a real single-node Slurm cluster.
#
# Starts munged, slurmctld and slurmd on this machine (as root, a generated
# slurm.conf for this host with 2 CPUs, proctrack/linuxproc, every state and
# log file under a temporary directory, ports picked free), then:
#  1. runs a 400-sample Monte Carlo sweep of the paper rig's PID + LQG2 with
#     the local executor, and the same sweep as a job array of 4 tasks;
#  2. while the array runs, cancels one running task that has written some
#     but not all of its rows (scancel JOB_TASK);
#  3. asserts the Slurm sweep completed after resubmitting that task, with
#     every sample present once, and its rows bitwise equal to the local ones.
# No mock scheduler: if the cluster cannot start, the test fails and says
# why (with the daemons' logs). Everything it started is stopped by PID.
#
# Usage: sweep_cluster.sh AMB_BINARY
set -euo pipefail
AMB=${1:?usage: sweep_cluster.sh AMB_BINARY}
fail() { echo "slurm.sweep: FAIL: $*" >&2; exit 1; }
[ "$(id -u)" -eq 0 ] || fail "needs root: munged, slurmctld and slurmd run as root here"
for b in munged slurmctld slurmd sbatch squeue scancel sinfo python3; do
  command -v "$b" >/dev/null 2>&1 || fail "'$b' not found: install the Debian packages slurm-wlm and munge (.ci/deps.sh)"
done

T=$(mktemp -d /tmp/amb-slurm.XXXXXX)
PIDS=()
cleanup() {
  local rc=$?
  SLURM_CONF=$T/slurm.conf scancel --quiet --user=root --partition=amb 2>/dev/null || true
  for ((i = ${#PIDS[@]} - 1; i >= 0; i--)); do kill "${PIDS[i]}" 2>/dev/null || true; done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  if [ $rc -ne 0 ]; then
    for f in munged.log slurmctld.log slurmd.log; do
      [ -f "$T/$f" ] && { echo "--- $f (tail)"; tail -n 25 "$T/$f"; }
    done
    ls "$T"/work/task_*.log >/dev/null 2>&1 && { echo "--- task logs"; tail -n 5 "$T"/work/task_*.log; }
  fi
  rm -rf "$T"
  exit $rc
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
NODE=$(hostname -s)
CTLD_PORT=$(free_port)
SLURMD_PORT=$(free_port)
mkdir -p "$T/ctld" "$T/spool" "$T/work" "$T/munge"
chmod 700 "$T/munge"

# munge: a fresh key, its own socket.
dd if=/dev/urandom of="$T/munge/munge.key" bs=1 count=1024 status=none
chmod 400 "$T/munge/munge.key"
munged -F -f --key-file="$T/munge/munge.key" --socket="$T/munge/socket" --pid-file="$T/munge/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munge/seed" > "$T/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$T/munge/socket" ] && break; sleep 0.1; done
[ -S "$T/munge/socket" ] || fail "munged did not create its socket"

cgroup_note="proctrack/linuxproc (no cgroup plugin: containers rarely delegate cgroups)"
cat > "$T/slurm.conf" <<CONF
ClusterName=ambtest
SlurmctldHost=$NODE(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$T/munge/socket
CredType=cred/munge
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
StateSaveLocation=$T/ctld
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
# $cgroup_note
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
MinJobAge=30
KillWait=2
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=amb Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$T/slurm.conf

slurmctld -D -i -f "$SLURM_CONF" > "$T/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -N "$NODE" -f "$SLURM_CONF" > "$T/slurmd.out" 2>&1 &
PIDS+=($!)
state=""
for _ in $(seq 150); do
  state=$(sinfo -h -n "$NODE" -o '%T' 2>/dev/null || true)
  [ "$state" = "idle" ] && break
  sleep 0.2
done
[ "$state" = "idle" ] || fail "the single-node cluster did not come up (node state '${state:-none}'); $(cat "$T/slurmctld.out" "$T/slurmd.out" 2>/dev/null | tail -n 5)"
echo "cluster up: node $NODE idle, slurmctld :$CTLD_PORT, slurmd :$SLURMD_PORT"

# The study: the paper rig's PID + LQG2, kx, ki, delay, amplifier bandwidth, modal frequencies.
"$AMB" design-lqg --lqg LQG2 --out "$T/lqg2.json"
python3 - "$T" "$AMB" <<'PY'
import json, sys
t, amb = sys.argv[1], sys.argv[2]
c = json.load(open(t + "/lqg2.json")); c.pop("design", None); c.pop("checks", None)
def normal(name, pointers, std, power=1):
    return {"name": name, "pointers": pointers, "relative": True, "power": power,
            "distribution": {"type": "normal", "mean": 1.0, "std": std}}
spec = {"base": {"request": {"preset": "paper-rig", "controller": c}},
        "parameters": [normal("kx", ["/request/rotor/ambs/0/kx_n_m", "/request/rotor/ambs/1/kx_n_m"], 0.05),
                       normal("ki", ["/request/rotor/ambs/0/ki_n_a", "/request/rotor/ambs/1/ki_n_a"], 0.05),
                       {"name": "delay_samples", "pointer": "/request/loop/computation_delay_samples",
                        "distribution": {"type": "truncated_normal", "ci95": [0.8, 1.2]}},
                       normal("amplifier_bandwidth", ["/request/loop/amplifier_bandwidth_hz"], 0.05),
                       normal("modal_frequency_scale", ["/request/rotor/materials/0/youngs_modulus_pa"], 0.02, 2)],
        "sampling": {"method": "monte-carlo", "samples": 400}, "seed": 2026, "threads": 2}
json.dump(spec, open(t + "/local.json", "w"))
spec["executor"] = {"kind": "slurm", "tasks": 4, "retries": 2, "work_dir": t + "/work", "amb": amb,
                    "poll_s": 0.2, "timeout_s": 240}
json.dump(spec, open(t + "/slurm.json", "w"))
PY

t0=$(date +%s.%N)
"$AMB" sweep "$T/local.json" --rows "$T/local.jsonl" --out "$T/local_summary.json"
t1=$(date +%s.%N)
"$AMB" sweep "$T/slurm.json" --rows "$T/slurm.jsonl" --out "$T/slurm_summary.json" 2> "$T/slurm_driver.err" &
DRIVER=$!
PIDS+=($DRIVER)

# Cancel one running task with some but not all of its 100 rows.
killed=""
for _ in $(seq 600); do
  for k in 0 1 2 3; do
    f="$T/work/rows_$k.jsonl"
    [ -f "$f" ] || continue
    n=$(wc -l < "$f")
    if [ "$n" -ge 5 ] && [ "$n" -le 80 ]; then
      id=$(squeue -h -r -t RUNNING -o '%i %K' | awk -v k="$k" '$2 == k { print $1; exit }')
      if [ -n "$id" ]; then
        scancel "$id"
        killed="$id (task $k after $n rows)"
        break 2
      fi
    fi
  done
  kill -0 "$DRIVER" 2>/dev/null || break
  sleep 0.05
done
[ -n "$killed" ] || fail "found no running task to cancel mid-way"
echo "cancelled $killed"
wait "$DRIVER" || fail "the Slurm sweep failed: $(tail -n 5 "$T/slurm_driver.err")"
t2=$(date +%s.%N)

python3 - "$T" <<'PY'
import json, sys
t = sys.argv[1]
def rows(path):
    out = {}
    for line in open(path):
        i = json.loads(line)["sample_index"]
        assert i not in out, f"{path}: sample {i} twice"
        out[i] = line.rstrip("\n")
    return out
local, slurm = rows(t + "/local.jsonl"), rows(t + "/slurm.jsonl")
assert sorted(local) == list(range(400)), f"local: {len(local)} samples"
assert sorted(slurm) == list(range(400)), f"slurm: {len(slurm)} distinct samples, missing {sorted(set(range(400)) - set(slurm))[:10]}"
diff = [i for i in range(400) if local[i] != slurm[i]]
assert not diff, f"{len(diff)} rows differ, first {diff[0]}:\n{local[diff[0]]}\n{slurm[diff[0]]}"
s = json.load(open(t + "/slurm_summary.json"))
assert s["summary"]["complete"] and s["summary"]["rows"] == 400, s["summary"]
assert s["resubmitted"], "the cancelled task was not resubmitted"
l = json.load(open(t + "/local_summary.json"))
assert l["summary"] == s["summary"], "summaries differ"
print("rows bitwise identical: 400 of 400; resubmitted:", json.dumps(s["resubmitted"]))
PY
python3 -c "print('local %.1f s, slurm (4 tasks, one cancelled and resubmitted) %.1f s' % ($t1 - $t0, $t2 - $t1))"
echo "slurm.sweep: PASS"
