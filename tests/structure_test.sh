#!/usr/bin/env bash
# The house rules (scripts/check-structure.py): the repository passes, and a tree with each
# kind of violation fails, naming it. Usage: structure_test.sh REPO_ROOT
set -euo pipefail
repo=$1
check=(/usr/bin/python3 "$repo/scripts/check-structure.py")
"${check[@]}" --root "$repo"

tmp=$(mktemp -d "${TMPDIR:-/tmp}/pulsevs-structure.$$.XXXX")
trap 'rm -rf "$tmp"' EXIT
expect_violation() {  # NAME FILE CONTENT PATTERN
  local name=$1 file=$2 content=$3 pattern=$4
  rm -rf "$tmp/tree" && mkdir -p "$tmp/tree/$(dirname "$file")"
  printf '%s\n' "$content" > "$tmp/tree/$file"
  if out=$("${check[@]}" --root "$tmp/tree" --max-function-lines 5); then
    echo "FAIL: $name was not reported"; exit 1
  fi
  grep -q "$pattern" <<<"$out" || { echo "FAIL: $name: unexpected report: $out"; exit 1; }
  echo "ok: $name"
}
expect_violation "control includes sim" control/a.cc '#include "sim/run_scenario.h"' \
  "include direction: control/ may not include sim/run_scenario.h"
expect_violation "vision includes renderer" vision/a.h '#include "renderer/renderer.h"' \
  "include direction: vision/"
expect_violation "io includes sim" io/a.cc '#include "sim/scenario.h"' "include direction: io/"
expect_violation "sim includes tools" sim/a.cc '#include "tools/commands.h"' \
  "include direction: sim/"
expect_violation "core includes control" core/a.h '#include "control/pbvs.h"' \
  "include direction: core/"
expect_violation "control includes OpenCV" control/a.cc '#include <opencv2/core.hpp>' \
  "dependencies: control/"
expect_violation "EGL in a renderer header" renderer/a.h '#include <EGL/egl.h>' \
  "public header: EGL/egl.h"
expect_violation "MuJoCo in a robot header" robot/a.h '#include <mujoco/mujoco.h>' \
  "public header: mujoco"
expect_violation "yaml-cpp in a header" io/file.h '#include <yaml-cpp/yaml.h>' \
  "yaml-cpp only in io/yaml_util.h"
expect_violation "a long function" sim/a.cc "$(printf 'int F(int x) {\n%s  return x;\n}' \
  "$(for i in 1 2 3 4 5 6; do echo "  x += $i;"; done)")" "function length: F has 8 lines"
# What is allowed stays allowed.
rm -rf "$tmp/tree" && mkdir -p "$tmp/tree/sim" "$tmp/tree/tools" "$tmp/tree/vision"
printf '#include "vision/pipeline.h"\n#include "control/servo.h"\n' > "$tmp/tree/sim/a.cc"
printf '#include "sim/run_scenario.h"\n' > "$tmp/tree/tools/a.cc"
printf '#include <opencv2/core.hpp>\n#include "core/pose.h"\n' > "$tmp/tree/vision/a.cc"
"${check[@]}" --root "$tmp/tree" >/dev/null || { echo "FAIL: allowed includes reported"; exit 1; }
echo "structure_test: all checks passed"
