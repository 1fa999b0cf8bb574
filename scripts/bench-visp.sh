#!/usr/bin/env bash
# pulsevs's renderer next to ViSP's vpImageSimulator (tests/bench_visp_render.cc): installs
# libvisp-dev if it is missing, builds build-visp/bin/bench_visp_render and runs it.
# Usage: scripts/bench-visp.sh [extra benchmark args...], e.g. --benchmark_filter=half/
set -euo pipefail
cd "$(dirname "$0")/.."
if ! dpkg -s libvisp-dev >/dev/null 2>&1; then
  echo "bench-visp: installing libvisp-dev" >&2
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -q
  "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends libvisp-dev
fi
dir=build-visp
bash scripts/build.sh "$dir" -DPULSEVS_BUILD_VISP_BENCH=ON -DPULSEVS_WERROR=ON
cmake --build "$dir" --target bench_visp_render
"$dir/bin/bench_visp_render" --benchmark_repetitions=7 \
  --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true "$@"
