#!/usr/bin/env bash
# Installs what is missing, checks the style (clang-format) and the house rules, builds with
# warnings as errors and runs the whole test suite (the house rules again as a ctest).
# Usage: scripts/test.sh            (Release build in build/)
#        scripts/test.sh --sanitize (AddressSanitizer + UBSan build in build-asan/)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
if [ "${1:-}" = "--sanitize" ]; then
  bash scripts/build.sh build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPULSEVS_WERROR=ON \
    -DPULSEVS_SANITIZE=ON -DPULSEVS_BUILD_BENCHMARKS=OFF
  export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
  export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/.ci/lsan.supp:print_suppressions=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
  # llvmpipe rasterises on the calling thread: its worker threads, torn down as a test
  # process exits, can crash LeakSanitizer's exit-time stop-the-world ("Tracer caught
  # signal 11"), a failure of the sanitizer rather than of the test.
  export LP_NUM_THREADS=${LP_NUM_THREADS:-0}
  ctest --test-dir build-asan --output-on-failure -j "$jobs"
else
  bash scripts/check-format.sh
  /usr/bin/python3 scripts/check-structure.py
  bash scripts/build.sh build -DPULSEVS_WERROR=ON
  ctest --test-dir build --output-on-failure -j "$jobs"
fi
