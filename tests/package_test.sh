#!/usr/bin/env bash
# The installable CMake package: `cmake --install BUILD --prefix P`, then examples/cpp
# configured with find_package(pulsevs), built against P and run; its assets must come from P
# (not the source tree), also after P is moved (the package is relocatable).
# Usage: package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1
src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

cmake --install "$build" --prefix "$dir/prefix" > /dev/null
for f in lib/cmake/pulsevs/pulsevsConfig.cmake include/pulsevs/sim/run_scenario.h \
         share/pulsevs/assets/scenarios/default.yaml lib/libpulsevs_sim.a; do
  [ -f "$dir/prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
# No header of a third-party library that must stay private (GL, EGL, MuJoCo, OpenCV, Ceres).
if grep -rlE '#include <(GL|GLES|EGL|mujoco|opencv|ceres)' "$dir/prefix/include"; then
  echo "a public header includes a private dependency"; exit 1
fi
mv "$dir/prefix" "$dir/moved"
gen=()
command -v ninja > /dev/null && gen=(-G Ninja)
cmake -S "$src/examples/cpp" -B "$dir/example" "${gen[@]}" -DCMAKE_PREFIX_PATH="$dir/moved" \
  -DCMAKE_BUILD_TYPE=Release > "$dir/configure.log" 2>&1 || { cat "$dir/configure.log"; exit 1; }
cmake --build "$dir/example" > "$dir/build.log" 2>&1 || { cat "$dir/build.log"; exit 1; }
(cd "$dir" && env -u PULSEVS_ASSETS "$dir/example/pulsevs_example") > "$dir/out.txt"
cat "$dir/out.txt"
grep -qx "assets: $dir/moved/share/pulsevs/assets" "$dir/out.txt" ||
  { echo "assets not found from the install prefix"; exit 1; }
grep -q "^pwm: converged" "$dir/out.txt" || { echo "the example's run did not converge"; exit 1; }
echo "package: ok"
