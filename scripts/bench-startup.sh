#!/usr/bin/env bash
# Whole-process start-up of the CLI: runs `build/bin/pulsevs --help` (or the command given)
# REPS times after 3 warm-up runs and prints the median, min and max wall time in ms (JSON).
# Usage: scripts/bench-startup.sh [REPS] [-- COMMAND...]   (default 20, pulsevs --help)
set -euo pipefail
cd "$(dirname "$0")/.."
reps=${1:-20}
shift || true
[ "${1:-}" = "--" ] && shift
cmd=("$@")
[ ${#cmd[@]} -gt 0 ] || cmd=(build/bin/pulsevs --help)
/usr/bin/python3 - "$reps" "${cmd[@]}" <<'PY'
import json, statistics, subprocess, sys, time
reps, cmd = int(sys.argv[1]), sys.argv[2:]
def once():
    t = time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return (time.perf_counter() - t) * 1e3
for _ in range(3):
    once()
ms = [once() for _ in range(reps)]
print(json.dumps({"command": " ".join(cmd), "runs": reps, "median_ms": round(statistics.median(ms), 2),
                  "min_ms": round(min(ms), 2), "max_ms": round(max(ms), 2)}))
PY
