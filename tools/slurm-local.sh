#!/usr/bin/env bash
# A one-node Slurm cluster on localhost, to run a sweep's emitted job array for real:
# installs Debian's slurm-wlm and munge when missing, starts munged, slurmctld and slurmd with a
# private configuration under a temporary directory, submits a tiny sweep's array with
# `sbatch --wait`, checks every task's log is finished and indexed, then checks that a task
# killed with `scancel` leaves its index entry marked (not lost). The daemons are stopped on exit.
#
# Usage: tools/slurm-local.sh          (needs target/release/wavetank; run as root, or with sudo
#                                        for the install and the daemons)
# Env:   WAVETANK_SLURM_DIR            keep the state and logs here instead of a temporary dir
#        WAVETANK_SLURM_PORT           slurmctld's port (slurmd uses the next one; default 16817)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=$root/target/release/wavetank
[[ -x $bin ]] || { echo "slurm-local: $bin not built (cargo build --release)" >&2; exit 1; }

# --- install only what is missing ------------------------------------------------------------
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  echo "== installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get update -q
  timeout 900 apt-get install -y -q slurm-wlm munge
fi

work=${WAVETANK_SLURM_DIR:-$(mktemp -d /tmp/wavetank-slurm.XXXXXX)}
mkdir -p "$work"/{ctld,spool,munge,run}
port=${WAVETANK_SLURM_PORT:-16817}
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  [[ -n ${WAVETANK_SLURM_DIR:-} ]] || rm -rf "$work"
}
trap cleanup EXIT

# --- munge: a fresh key and a private socket -------------------------------------------------
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge/munge.key"
sock=$work/munge/munge.socket
timeout 20 munged --force --key-file="$work/munge/munge.key" --socket="$sock" \
  --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" \
  --seed-file="$work/munge/munged.seed"
pids+=("$(cat "$work/munge/munged.pid")")

# --- slurm.conf: one node, no cgroups ---------------------------------------------------------
mem_mb=$(( $(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 * 9 / 10 ))
export SLURM_CONF=$work/slurm.conf
cat >"$SLURM_CONF" <<CONF
ClusterName=wavetank-local
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$work/ctld
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
MpiDefault=none
ReturnToService=2
KillWait=20
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF

echo "== starting slurmctld and slurmd (state in $work)"
slurmctld -i
for _ in $(seq 100); do [[ -s $work/run/slurmctld.pid ]] && break; sleep 0.1; done
pids+=("$(cat "$work/run/slurmctld.pid")")
slurmd -N localhost
for _ in $(seq 100); do [[ -s $work/run/slurmd.pid ]] && break; sleep 0.1; done
pids+=("$(cat "$work/run/slurmd.pid")")
for _ in $(seq 150); do
  sinfo -h -N -o %t 2>/dev/null | grep -Eq '^(idle|mix|alloc)' && break
  sleep 0.2
done
sinfo -N -o "%N %t %c %m" || { cat "$work"/slurm*.log >&2; exit 1; }

# --- a tiny sweep, emitted as an array and run to the end --------------------------------------
cp tests/cases/tiny.json "$work/tiny.json"
cat >"$work/array.json" <<'JSON'
{"name": "slurm", "base": "tiny.json",
 "grid": {"duration": [0.2], "wavemaker.amplitude": [0.004, 0.006, 0.008]}}
JSON
"$bin" sweep "$work/array.json" --out-dir "$work/out" --emit-slurm "$work/array.sh" --threads 1
echo "== sbatch --wait (3 tasks)"
t0=$SECONDS
timeout 300 sbatch --wait --chdir="$work" "$work/array.sh"
echo "array finished in $((SECONDS - t0)) s"
python3 - "$work/out" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
idx = json.loads((out / "index.json").read_text())
bad = [r for r in idx["runs"] if r["status"] != "finished" or not (out / r["log"]).is_file()]
assert len(idx["runs"]) == 3 and not bad, f"not every task finished and indexed: {bad}"
print("every task's log is indexed as finished:", [r["log"] for r in idx["runs"]])
PY
for log in "$work"/out/slurm-*.mcap; do
  timeout 60 "$root/target/release/wavetank-analyze" info "$log" | grep -q "status finished" \
    || { echo "slurm-local: $log is not finished" >&2; exit 1; }
done

# --- scancel a running task: its entry stays, marked ------------------------------------------
cat >"$work/cancel.json" <<'JSON'
{"name": "cancel", "base": "tiny.json", "list": [{"duration": 30.0}]}
JSON
"$bin" sweep "$work/cancel.json" --out-dir "$work/cancel" --emit-slurm "$work/cancel.sh" --threads 1
job=$(sbatch --parsable --chdir="$work" "$work/cancel.sh")
job=${job%%;*}
echo "== submitted job $job; cancelling it once its log is being written"
for _ in $(seq 600); do
  if compgen -G "$work/cancel/cancel-0-*.mcap" >/dev/null && grep -q '"running"' "$work/cancel/index.json" 2>/dev/null; then
    break
  fi
  sleep 0.1
done
sleep 1
scancel "$job"
for _ in $(seq 600); do [[ -z $(squeue -h -j "$job" 2>/dev/null) ]] && break; sleep 0.1; done
python3 - "$work/cancel" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
idx = json.loads((out / "index.json").read_text())
[r] = idx["runs"]
assert r["status"] in ("interrupted", "killed", "running"), f"entry not marked: {r}"
print(f"the cancelled task's entry: status {r['status']}, exit code {r['exit_code']}, reason {r['reason']!r}")
PY
for log in "$work"/cancel/cancel-0-*.mcap; do
  timeout 60 "$root/target/release/wavetank-analyze" info "$log" | grep -Eq "status (interrupted|running)" \
    || { echo "slurm-local: the cancelled task's log $log says neither interrupted nor running" >&2; exit 1; }
done
echo "slurm-local: passed"
