#!/usr/bin/env bash
# The README's Slurm array script, run for real on a one-node cluster started here:
#   1. installs slurm-wlm and munge with apt-get when they are missing (needs root);
#   2. starts munged, slurmctld and slurmd (as root) in a temporary folder, with a slurm.conf
#      naming this host with its CPUs and memory (`slurmd -C`), at 127.0.0.1 (no name lookup),
#      on ports of their own;
#   3. extracts the README's script (the ```sh block after "A Slurm job array:") so the two
#      cannot drift, and submits it as an array of N tasks (N = min(4, CPUs), at least 2),
#      CPUs per task = CPUs / N;
#   4. `psc merge`s the shards and compares the merged folder with results/ byte for byte;
#   5. stops everything it started and removes the folder (on any exit).
# Every wait has a timeout. Without root or apt-get it prints "skipped" and exits 0, unless
# PSC_SLURM_REQUIRED=1 (then it fails). Exit 1 when the merge differs from results/.
# Usage: bash scripts/slurm-check.sh [PSC_BINARY]   (default target/release/psc)
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
psc=${1:-$repo/target/release/psc}
# absolute: it is linked into the cluster's own bin folder, and the jobs run elsewhere
psc=$(readlink -f "$psc")
say() { echo "slurm-check: $*"; }
skip() {
  if [ "${PSC_SLURM_REQUIRED:-0}" = 1 ]; then
    say "cannot run: $*" >&2
    exit 1
  fi
  say "skipped ($*)"
  exit 0
}
[ -x "$psc" ] || { say "no psc binary at $psc (cargo build --release)" >&2; exit 1; }

# 1. the packages
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  [ "$(id -u)" = 0 ] || skip "slurm-wlm and munge are not installed and this is not root"
  command -v apt-get >/dev/null || skip "slurm-wlm and munge are not installed and there is no apt-get"
  say "installing slurm-wlm and munge"
  export DEBIAN_FRONTEND=noninteractive
  if ! timeout 600 apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null; then
    timeout 300 apt-get update -qq >/dev/null || true
    timeout 600 apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null \
      || skip "apt-get could not install slurm-wlm and munge"
  fi
fi
[ "$(id -u)" = 0 ] || skip "slurmctld and slurmd are started as root here"

# 2. a one-node cluster in a temporary folder
tmp=$(mktemp -d /tmp/psc-slurm.XXXXXX)
chmod 700 "$tmp"
pids=()
cleanup() {
  local rc=$?
  if [ -n "${SLURM_CONF:-}" ] && [ -n "${jobid:-}" ]; then
    timeout 10 scancel "$jobid" 2>/dev/null || true
  fi
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [ "$rc" != 0 ]; then
    for log in "$tmp"/*.log "$tmp"/out/*.out; do
      [ -f "$log" ] && { echo "--- $log"; tail -n 20 "$log"; }
    done
  fi
  rm -rf "$tmp"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

host=$(hostname -s)
node=$(slurmd -C | head -n 1) # NodeName=<host> CPUs=… RealMemory=…
cpus=$(sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' <<<"$node")
[ -n "$cpus" ] || { say "cannot read this host's CPUs from slurmd -C: $node" >&2; exit 1; }
n=$((cpus < 4 ? cpus : 4))
n=$((n < 2 ? 2 : n))
per_task=$((cpus / n > 0 ? cpus / n : 1))

mkdir -p "$tmp/state" "$tmp/spool" "$tmp/out"
head -c 1024 /dev/urandom >"$tmp/munge.key"
chmod 400 "$tmp/munge.key"
munged --foreground --force --key-file="$tmp/munge.key" --socket="$tmp/munge.sock" \
  --pid-file="$tmp/munged.pid" --log-file="$tmp/munged.log" --seed-file="$tmp/munge.seed" \
  >"$tmp/munged.stdout.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -S "$tmp/munge.sock" ] && break; sleep 0.1; done
[ -S "$tmp/munge.sock" ] || { say "munged did not start" >&2; exit 1; }

port=$((20000 + RANDOM % 20000))
cat >"$tmp/slurm.conf" <<EOF
ClusterName=psccheck
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldTimeout=30
SlurmdTimeout=30
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=check Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/slurmctld.stdout.log" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >"$tmp/slurmd.stdout.log" 2>&1 &
pids+=($!)
idle=
for _ in $(seq 120); do
  if timeout 5 sinfo -h -o '%t' 2>/dev/null | grep -qx 'idle'; then idle=1; break; fi
  sleep 0.5
done
[ -n "$idle" ] || { say "the node did not come up idle within 60 s" >&2; exit 1; }
say "one-node cluster up on $host: $cpus CPUs; an array of $n tasks, $per_task CPUs each"

# 3. the README's script, as the README writes it
awk '/A Slurm job array:/ { f = 1; next } f && /^```sh$/ { s = 1; next } s && /^```$/ { exit } s' \
  README.md >"$tmp/shard.sh"
grep -q -- '--shard' "$tmp/shard.sh" || { say "no Slurm script found in README.md" >&2; exit 1; }
mkdir -p "$tmp/bin"
ln -s "$psc" "$tmp/bin/psc"
# the script reads `problems` relative to its folder: the repository's own, linked
ln -s "$repo/problems" "$tmp/problems"
jobid=$(PATH="$tmp/bin:$PATH" sbatch --parsable --export=ALL --chdir="$tmp" \
  --array=1-"$n" --cpus-per-task="$per_task" --output="$tmp/out/%A_%a.out" "$tmp/shard.sh")
say "submitted array job $jobid"
done_=
for _ in $(seq 1200); do # 10 minutes
  if [ -z "$(timeout 5 squeue -h -j "$jobid" -o '%i' 2>/dev/null)" ]; then done_=1; break; fi
  sleep 0.5
done
[ -n "$done_" ] || { say "the array did not finish within 10 minutes" >&2; exit 1; }
for k in $(seq "$n"); do
  [ -f "$tmp/shards/$k/SHARD-$k-of-$n.json" ] || { say "shard $k/$n missing" >&2; exit 1; }
done

# 4. merge and compare with results/
timeout 600 "$psc" merge "$tmp"/shards/* --out "$tmp/merged" --quiet
if diff -r "$repo/results" "$tmp/merged" >"$tmp/diff.log"; then
  say "ok: $n shards merged into exactly results/ ($(ls "$tmp/merged" | wc -l) files)"
else
  say "the merged shards differ from results/:" >&2
  head -n 20 "$tmp/diff.log" >&2
  exit 1
fi
