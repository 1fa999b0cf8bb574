#!/usr/bin/env bash
# The plot scripts, headless: a run directory and a sweep directory become PNG files.
# Usage: plot_test.sh PULSEVS_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
is_png() { [ "$(head -c 8 "$1" | od -An -tx1 | tr -d ' \n')" = "89504e470d0a1a0a" ]; }

"$bin" run --case 10,10,30 --modes gain,pwm,pfm --no-timing --out "$dir/run" > /dev/null
/usr/bin/python3 "$src/tools/plot_run.py" "$dir/run" > /dev/null
for f in fig_trajectory fig_centre fig_velocity fig_distance; do
  is_png "$dir/run/$f.png" || { echo "missing or not a PNG: $f.png"; exit 1; }
done
# A run directory without traces is a usage error (exit 2).
mkdir -p "$dir/empty"
if /usr/bin/python3 "$src/tools/plot_run.py" "$dir/empty" 2> /dev/null; then
  echo "plot_run.py accepted a folder without traces"; exit 1
fi

# The image paths of run folders, one panel each; a trace without the x<i>, y<i> columns is
# projected from its pose; a folder without a summary is an input error (exit 2).
/usr/bin/python3 "$src/tools/plot_image_paths.py" "$dir/run" --out "$dir/paths.png" > /dev/null
is_png "$dir/paths.png" || { echo "plot_image_paths.py wrote no PNG"; exit 1; }
mkdir -p "$dir/pose-only"
cp "$dir/run/summary.json" "$dir/pose-only/"
cut -d, -f1-17 "$dir/run/trace_pwm.csv" > "$dir/pose-only/trace_pwm.csv"
/usr/bin/python3 "$src/tools/plot_image_paths.py" "$dir/run" "$dir/pose-only" --label a --label b \
  --margin-px 30 --out "$dir/paths2.png" > /dev/null
is_png "$dir/paths2.png" || { echo "plot_image_paths.py wrote no PNG for two folders"; exit 1; }
if /usr/bin/python3 "$src/tools/plot_image_paths.py" "$dir/empty" --out "$dir/p3.png" 2> /dev/null
then
  echo "plot_image_paths.py accepted a folder without a summary"; exit 1
fi

"$bin" sweep "$src/assets/studies/smoke.yaml" --out "$dir/sweep" > /dev/null
/usr/bin/python3 "$src/tools/plot_sweep.py" "$dir/sweep" > /dev/null
found=$(ls "$dir/sweep"/*.png | wc -l)
[ "$found" -ge 1 ] || { echo "plot_sweep.py wrote no PNG"; exit 1; }
for f in "$dir/sweep"/*.png; do is_png "$f" || { echo "not a PNG: $f"; exit 1; }; done
# A robot run adds the joint, torque and spectrum panels.
"$bin" run "$src/assets/scenarios/robot-gantry.yaml" --case 10,10,30 --modes gain,pwm --no-timing \
  --out "$dir/robot" > /dev/null
/usr/bin/python3 "$src/tools/plot_run.py" "$dir/robot" > /dev/null
for f in fig_joints fig_torques fig_spectrum; do
  is_png "$dir/robot/$f.png" || { echo "missing or not a PNG: robot $f.png"; exit 1; }
done
[ ! -e "$dir/run/fig_joints.png" ] || { echo "fig_joints.png for a run without a robot"; exit 1; }

# pulsevs vary --plot: vary.png through the command (posix_spawn, no shell).
cat > "$dir/base.yaml" <<'YAML'
initial: {paper_case: [10, 10, 30]}
run: {max_time_s: 1.0}
modes: [gain, pwm]
YAML
printf 'base: base.yaml\nvary: {control.lambda: [0.5, 1, 2]}\ntable: [epsilon_table, delta_table]\n' \
  > "$dir/vary.yaml"
"$bin" vary "$dir/vary.yaml" --out "$dir/vary" --plot > /dev/null
is_png "$dir/vary/vary.png" || { echo "pulsevs vary --plot wrote no vary.png"; exit 1; }
echo "plot scripts: ok"
