#!/usr/bin/env bash
# The README's Slurm recipe, run for real on this one machine: Debian's slurm-wlm (and munge)
# with a minimal slurm.conf for localhost, slurmctld and slurmd started here (as root, in a
# temporary folder, stopped on exit), the documented job array of sweep shards submitted with
# sbatch and waited for, the shards merged, and the merge compared byte for byte with the same
# sweep unsharded. Prints the timing; exit status 0 when the two are identical.
# Usage: scripts/slurm-local.sh [STUDY.yaml] [SHARDS]   (default: assets/studies/smoke.yaml, 3)
# Needs root (the daemons) and `apt-get install slurm-wlm` (scripts/install-deps.sh --slurm).
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-assets/studies/smoke.yaml}
shards=${2:-3}
bin=$(pwd)/build/bin/pulsevs
[ -x "$bin" ] || { echo "slurm-local: build first (build/bin/pulsevs)"; exit 2; }
command -v slurmctld > /dev/null || { echo "slurm-local: slurm-wlm is not installed"; exit 2; }
work=$(mktemp -d /tmp/pulsevs-slurm.XXXXXX)
chmod 755 "$work"  # munge runs as its own user
host=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
  wait 2> /dev/null || true
}
trap cleanup EXIT

# munge: the key, and the daemon (it refuses root without --force).
mkdir -p "$work/munge" /run/munge
[ -f /etc/munge/munge.key ] || mungekey --create --keyfile /etc/munge/munge.key
chown -R munge:munge /etc/munge /run/munge "$work/munge" 2> /dev/null || true
if ! pgrep -x munged > /dev/null; then
  runuser -u munge -- /usr/sbin/munged --pid-file "$work/munge/munged.pid" \
    --log-file "$work/munge/munged.log" --seed-file "$work/munge/munged.seed"
fi

mkdir -p "$work/state" "$work/spool" "$work/log"
cat > "$work/slurm.conf" << CONF
ClusterName=pulsevs-local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
MpiDefault=none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
/usr/sbin/slurmctld -D -f "$SLURM_CONF" > "$work/log/slurmctld.out" 2>&1 &
pids+=($!)
/usr/sbin/slurmd -D -f "$SLURM_CONF" > "$work/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
  sinfo -h -o %T 2> /dev/null | grep -qE '^idle' && break
  sleep 1
done
sinfo -h -o "%P %D %T %c" || { cat "$work/log/"*; exit 1; }

# The recipe of docs/studies.md as written (2 cores and 1 GB a shard, --jobs 2), with this
# study and shard count; on a 2-core machine the shards run one after the other.
cat > "$work/array.sh" << JOB
#!/bin/bash
#SBATCH --array=1-$shards
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --output=$work/log/shard-%a.out
$bin sweep $(pwd)/$study --out $work/out/shard-\${SLURM_ARRAY_TASK_ID} \\
    --shard \${SLURM_ARRAY_TASK_ID}/$shards --jobs 2 --resume
JOB
start=$(date +%s.%N)
sbatch --wait "$work/array.sh"
end=$(date +%s.%N)
"$bin" merge "$work"/out/shard-*/results.csv --out "$work/merged.csv"
t0=$(date +%s.%N)
"$bin" sweep "$study" --out "$work/whole" --jobs 1 > /dev/null
t1=$(date +%s.%N)
if cmp "$work/merged.csv" "$work/whole/results.csv"; then
  echo "slurm-local: $shards shards by sbatch in $(echo "$end - $start" | bc) s, merged, byte-identical to the unsharded sweep ($(echo "$t1 - $t0" | bc) s); $(($(wc -l < "$work/merged.csv") - 1)) rows"
  rm -rf "$work"
else
  echo "slurm-local: the merged shards differ from the unsharded sweep (kept in $work)"
  exit 1
fi
