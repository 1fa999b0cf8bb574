#!/usr/bin/env bash
# Installs the Debian 12 packages pulsevs needs. Idempotent: does nothing when all are present.
# --slurm also installs slurm-wlm (and munge) for scripts/slurm-local.sh.
set -euo pipefail
pkgs=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libceres-dev libopencv-dev libassimp-dev libyaml-cpp-dev
  libegl-dev libgles-dev libegl-mesa0 libgl1-mesa-dri libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  python3 python3-matplotlib python3-numpy parallel pybind11-dev python3-pybind11 python3-pytest python3-venv python3-pandas
  libmujoco-dev libqhull-dev libgl-dev liborocos-kdl-dev clang-format
  clang libclang-rt-14-dev
)
[ "${1:-}" = "--slurm" ] && pkgs+=(slurm-wlm munge bc)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
echo "install-deps: installing ${missing[*]}" >&2
sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
