#!/usr/bin/env bash
# The installable CMake package: `cmake --install BUILD --prefix P`, then examples/cpp
# configured with find_package(pulsevs), built against P and run; its assets must come from P
# (not the source tree), also after P is moved (the package is relocatable); then the Python
# module imported from P in a fresh virtual environment.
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
# The Python module from the moved prefix, in a fresh virtual environment (Debian's numpy
# seen through --system-site-packages), its assets from the prefix too.
py="$dir/moved/lib/python3/dist-packages"
if [ -d "$py/pulsevs" ]; then
  /usr/bin/python3 -m venv --system-site-packages --without-pip "$dir/venv"
  (cd "$dir" && env -u PULSEVS_ASSETS PYTHONPATH="$py" "$dir/venv/bin/python" - "$dir/moved" <<'PY'
import os, sys
import pulsevs
prefix = sys.argv[1]
assert pulsevs.__file__.startswith(prefix), pulsevs.__file__
assert pulsevs.assets_dir() == os.path.join(prefix, "share/pulsevs/assets"), pulsevs.assets_dir()
s = pulsevs.load_scenario(os.path.join(pulsevs.assets_dir(), "scenarios/default.yaml"),
                          **{"modes": ["pwm"], "run.max_time_s": 0.2})
r = pulsevs.run(s)
assert r.trace("pwm")["t"].size == 101 and r.frames("pwm")["frame"].size == 5  # 0.2 s
print("python: import and run from the prefix ok")
PY
  ) || { echo "the Python module does not work from the install prefix"; exit 1; }
fi
echo "package: ok"
