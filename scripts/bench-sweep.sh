#!/usr/bin/env bash
# Sweep throughput against the number of workers: runs STUDY with --jobs 1 and --jobs N
# alternately, REPS times each, and prints the median runs per minute of each and their
# ratio (JSON). Usage: scripts/bench-sweep.sh [STUDY] [REPS] [N]
# (default assets/studies/noise-180-small.yaml, 5, 2). Needs a Release build in build/.
set -euo pipefail
cd "$(dirname "$0")/.."
study=${1:-assets/studies/noise-180-small.yaml}
reps=${2:-5}
n=${3:-2}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for ((i = 0; i < reps; i++)); do
  for j in 1 "$n"; do
    build/bin/pulsevs sweep "$study" --out "$tmp/out" --jobs "$j" > "$tmp/jobs$j.$i.json"
    rm -rf "$tmp/out"
  done
done
/usr/bin/python3 - "$tmp" "$reps" "$n" "$study" <<'EOF'
import json, statistics, sys
tmp, reps, n, study = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
def runs(j, key):
    return [json.load(open(f"{tmp}/jobs{j}.{i}.json"))[key] for i in range(reps)]
one, many = statistics.median(runs(1, "runs_per_minute")), statistics.median(runs(n, "runs_per_minute"))
print(json.dumps({
    "study": study, "repetitions": reps,
    "runs_per_minute_jobs_1": round(one, 1),
    f"runs_per_minute_jobs_{n}": round(many, 1),
    "ratio": round(many / one, 3),
    "cpu_s_per_run_jobs_1": round(statistics.median(runs(1, "cpu_s_per_run")), 3),
    "peak_rss_mib_per_worker": round(max(runs(n, "peak_rss_mib_per_worker")), 1),
}, indent=2))
EOF
