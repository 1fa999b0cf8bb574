#!/usr/bin/env bash
# The house rules (scripts/check-structure.py): a tree with one violation of each rule fails,
# naming it; a tree of allowed includes and short functions passes; and so does the
# repository. Usage: structure_test.sh REPO_ROOT
set -euo pipefail
repo=$1
check=(/usr/bin/python3 "$repo/scripts/check-structure.py")

tmp=$(mktemp -d "${TMPDIR:-/tmp}/pulsevs-structure.$$.XXXX")
trap 'rm -rf "$tmp"' EXIT
# A function NAME whose body spans N lines in all, opened by HEAD (e.g. "int F(int x)").
body() {  # HEAD N [INDENT]
  local head=$1 n=$2 indent=${3:-}
  printf '%s%s {\n' "$indent" "$head"
  for ((i = 0; i < n - 2; ++i)); do printf '%s  x += %d;\n' "$indent" "$i"; done
  printf '%s}\n' "$indent"
}
expect_violation() {  # NAME FILE CONTENT PATTERN [CHECK-OPTIONS...]
  local name=$1 file=$2 content=$3 pattern=$4
  shift 4
  local options=("$@")
  [ ${#options[@]} -gt 0 ] || options=(--max-function-lines 5)
  rm -rf "$tmp/tree" && mkdir -p "$tmp/tree/$(dirname "$file")"
  printf '%s\n' "$content" > "$tmp/tree/$file"
  if out=$("${check[@]}" --root "$tmp/tree" "${options[@]}"); then
    echo "FAIL: $name was not reported"; exit 1
  fi
  grep -qF -- "$pattern" <<<"$out" || { echo "FAIL: $name: unexpected report: $out"; exit 1; }
  [ "$(grep -cE '^[^ ]+:[0-9]+: ' <<<"$out")" -eq 1 ] || { echo "FAIL: $name: more than one report: $out"; exit 1; }
  echo "ok: $name"
}

# 1. Direction of includes.
expect_violation "control includes sim" control/a.cc '#include "sim/run_scenario.h"' \
  "control/a.cc:1: include direction: control/ may not include sim/run_scenario.h"
expect_violation "control includes ../sim" control/a.cc '#include "../sim/run_scenario.h"' \
  "include direction: control/ may not include sim/run_scenario.h (as ../sim/run_scenario.h)"
expect_violation "robot includes ./../vision" robot/a.h '#include "./../vision/types.h"' \
  "include direction: robot/ may not include vision/types.h"
expect_violation "renderer includes <sim/...>" renderer/a.cc '#include <sim/render.h>' \
  "include direction: renderer/ may not include sim/render.h"
expect_violation "vision includes renderer" vision/a.h '#include "renderer/renderer.h"' \
  "include direction: vision/"
expect_violation "io includes sim" io/a.cc '#include "sim/scenario.h"' "include direction: io/"
expect_violation "core includes control" core/a.h '#include "control/pbvs.h"' \
  "include direction: core/"
expect_violation "core includes ../io" core/a.cc '#include "../io/file.h"' \
  "include direction: core/ may not include io/file.h"
expect_violation "sim includes tools" sim/a.cc '#include "tools/commands.h"' \
  "include direction: sim/"
expect_violation "sim includes studies" sim/a.cc '#include "studies/sweep.h"' \
  "include direction: sim/ may not include studies/sweep.h"
expect_violation "sim includes tests" sim/a.h '#include "tests/test_util.h"' \
  "include direction: sim/ may not include tests/test_util.h"
expect_violation "studies includes tools" studies/a.cc '#include "tools/commands.h"' \
  "include direction: studies/ may not include tools/commands.h"
expect_violation "tools includes control" tools/a.cc '#include "control/pbvs.h"' \
  "include direction: tools/ may not include control/pbvs.h"
expect_violation "tools includes ../renderer" tools/a.cc '#include "../renderer/renderer.h"' \
  "include direction: tools/ may not include renderer/renderer.h"
expect_violation "python includes robot" python/a.cc '#include "robot/arm.h"' \
  "include direction: python/ may not include robot/arm.h"

# 2. Dependencies of control/ and core/.
expect_violation "control includes OpenCV" control/a.cc '#include <opencv2/core.hpp>' \
  "dependencies: control/ may not include opencv2/core.hpp"
expect_violation "control includes MuJoCo" control/a.h '#include <mujoco/mujoco.h>' \
  "dependencies: control/ may not include mujoco/mujoco.h"
expect_violation "control includes yaml-cpp" control/a.cc '#include <yaml-cpp/yaml.h>' \
  "dependencies: control/ may not include yaml-cpp/yaml.h"
expect_violation "control includes nlohmann/json" control/a.cc '#include <nlohmann/json.hpp>' \
  "dependencies: control/ may not include nlohmann/json.hpp"
expect_violation "control includes another JSON" control/a.cc '#include <json/json.h>' \
  "dependencies: control/ may not include json/json.h"
expect_violation "core includes libpng" core/a.cc '#include <png.h>' \
  "dependencies: core/ may include only the standard library and Eigen, not png.h"
expect_violation "core includes CLI11" core/a.h '#include <CLI/CLI.hpp>' \
  "dependencies: core/ may include only the standard library and Eigen, not CLI/CLI.hpp"

# 3. Public headers keep engines private.
expect_violation "EGL in a renderer header" renderer/a.h '#include <EGL/egl.h>' \
  "public header: EGL/egl.h"
expect_violation "MuJoCo in a robot header" robot/a.h '#include <mujoco/mujoco.h>' \
  "public header: mujoco"
expect_violation "MuJoCo in a robot header, quoted" robot/a.h '#include "mujoco/mujoco.h"' \
  "public header: mujoco/mujoco.h"
expect_violation "OpenCV in a vision header" vision/a.h '#include <opencv2/core.hpp>' \
  "public header: opencv2/core.hpp"
expect_violation "MuJoCo in a sim header" sim/a.h '#include <mujoco/mujoco.h>' \
  "sim/a.h:1: public header: mujoco/mujoco.h"
expect_violation "OpenCV in a sim header" sim/a.h '#include <opencv2/imgproc.hpp>' \
  "public header: opencv2/imgproc.hpp"
expect_violation "EGL in a studies header" studies/a.h '#include <EGL/egl.h>' \
  "studies/a.h:1: public header: EGL/egl.h"
expect_violation "GL in a studies header" studies/a.h '#include <GLES3/gl3.h>' \
  "public header: GLES3/gl3.h"
expect_violation "Ceres in a studies header" studies/a.h '#include <ceres/ceres.h>' \
  "public header: ceres/ceres.h"
expect_violation "assimp in a sim header" sim/a.h '#include <assimp/scene.h>' \
  "public header: assimp/scene.h"
expect_violation "libpng in an io header" io/a.h '#include <png.h>' "io/a.h:1: public header: png.h"
expect_violation "zlib in an io header" io/a.h '#include <zlib.h>' "public header: zlib.h"
expect_violation "yaml-cpp in a header" io/file.h '#include <yaml-cpp/yaml.h>' \
  "yaml-cpp only in io/yaml_util.h"

# 4. Private headers stay private.
expect_violation "another library's private header" sim/a.cc '#include "robot/mujoco_internal.h"' \
  "private header: robot/mujoco_internal.h is internal to robot/"
expect_violation "a private header in a public one" robot/arm.h '#include "robot/mujoco_internal.h"' \
  "private header: public header robot/arm.h includes robot/mujoco_internal.h"

# 5. Function length, in .cc files and headers, however the function is written.
expect_violation "a long function" sim/a.cc "$(body 'int F(int x)' 8)" \
  "sim/a.cc:1: function length: F has 8 lines (at most 5)"
expect_violation "the default limit of 60" control/a.cc "$(body 'int F(int x)' 61)" \
  "function length: F has 61 lines (at most 60)" --root "$tmp/tree"
expect_violation "a long inline function in a header" vision/a.h \
  "$(printf 'namespace v {\n'; body 'inline int F(int x)' 6; printf '}\n')" \
  "vision/a.h:2: function length: F has 6 lines"
expect_violation "a long member function in a class body" renderer/a.h \
  "$(printf 'class A {\n public:\n'; body 'int Get(int x) const' 6 '  '; printf '};\n')" \
  "renderer/a.h:3: function length: Get has 6 lines"
expect_violation "a long const& member function" robot/a.cc \
  "$(body 'const std::vector<int>& A::Items() const&' 7)" "function length: A::Items has 7 lines"
expect_violation "a long && noexcept(...) member function" io/a.cc \
  "$(body 'std::string A::Take() && noexcept(false)' 7)" "function length: A::Take has 7 lines"
expect_violation "a long function with a trailing return type" control/a.cc \
  "$(body 'auto F(int x) -> decltype(x + 1)' 7)" "function length: F has 7 lines"
expect_violation "a long constructor with brace initialisers" vision/a.cc \
  "$(body 'A::A(int a) : a_{a}, b_(a), c_{{1, 2}}' 7)" "function length: A::A has 7 lines"
expect_violation "a long function after braces in literals and comments" renderer/a.cc \
  "$(printf 'const char* kS = R"(void main() { {\n)";\nchar c = %s; // {\n/* { */\n' "'{'"
     body 'void Draw()' 7)" "renderer/a.cc:5: function length: Draw has 7 lines"
expect_violation "a long lambda at namespace scope" sim/a.cc \
  "$(body 'const auto kF = [](int x)' 6; echo ';')" "function length: kF (lambda) has 6 lines"

# What is allowed stays allowed.
rm -rf "$tmp/tree" && mkdir -p "$tmp/tree"/{sim,studies,tools,python,vision,robot,io,control,tests}
printf '#include "vision/pipeline.h"\n#include "control/servo.h"\n#include "../robot/arm.h"\n' \
  > "$tmp/tree/sim/a.cc"
printf '#include "sim/run_scenario.h"\n#include "robot/arm.h"\n#include "studies/b.h"\n' \
  > "$tmp/tree/studies/a.cc"
printf '#include "sim/run_scenario.h"\n#include "studies/sweep.h"\n#include "core/pose.h"\n#include "io/text.h"\n#include "tools/commands.h"\n' \
  > "$tmp/tree/tools/a.cc"
printf '#include "studies/sweep.h"\n#include "io/file.h"\n' > "$tmp/tree/python/a.cc"
printf '#include <opencv2/core.hpp>\n#include "core/pose.h"\n#include "pipeline.h"\n#include "./types.h"\n' \
  > "$tmp/tree/vision/a.cc"
printf '#include <mujoco/mujoco.h>\n#include "robot/mujoco_internal.h"\n' > "$tmp/tree/robot/a.cc"
printf '#include <mujoco/mujoco.h>\n' > "$tmp/tree/robot/mujoco_internal.h"
printf '#include <opencv2/core.hpp>\n#include <EGL/egl.h>\n' > "$tmp/tree/sim/engines_internal.h"
printf '#include <png.h>\n#include <zlib.h>\n#include <yaml-cpp/yaml.h>\n' > "$tmp/tree/io/png_io.cc"
printf '#include <yaml-cpp/yaml.h>\n' > "$tmp/tree/io/yaml_util.h"
printf '#include <Eigen/Core>\n#include <vector>\n// #include "sim/x.h"\n/* #include <mujoco/mujoco.h> */\n' \
  > "$tmp/tree/control/a.h"
printf '#include "robot/mujoco_internal.h"\n#include "tools/commands.h"\n#include <mujoco/mujoco.h>\n' \
  > "$tmp/tree/tests/a_test.cc"
body 'int F(int x) const&' 60 > "$tmp/tree/control/a.cc"
body 'int G(int x)' 90 > "$tmp/tree/tests/b_test.cc"  # tests/ are not measured
"${check[@]}" --root "$tmp/tree" >/dev/null ||
  { echo "FAIL: allowed includes reported:"; "${check[@]}" --root "$tmp/tree"; exit 1; }
echo "ok: a clean tree passes"

# The repository itself.
"${check[@]}" --root "$repo"
echo "structure_test: all checks passed"
