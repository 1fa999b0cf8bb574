#!/usr/bin/env bash
# Hostile inputs, one or more per class of issue 20, each under a time limit (20 s) and an
# address-space limit (2 GiB: a refusal must come before the memory the input asks for):
# every one must exit 2 with a one-line message naming the file and key, and write nothing.
# Usage: hostile_test.sh PULSEVS_BINARY SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
failed=0

# expect NAME PATTERN -- ARGS...: exit 2, one stderr line matching PATTERN, no $dir/out.
expect() {
  local name=$1 pattern=$2
  shift 3
  rm -rf "$dir/out"
  local rc=0
  (ulimit -v 2097152; timeout 20 "$bin" "$@" > /dev/null 2> "$dir/err") || rc=$?
  local lines
  lines=$(wc -l < "$dir/err")
  if [ "$rc" -ne 2 ] || [ "$lines" -ne 1 ] || ! grep -qE -- "$pattern" "$dir/err" ||
    [ -e "$dir/out" ]; then
    echo "FAIL $name: exit $rc, $lines lines, out $( [ -e "$dir/out" ] && echo written || echo none):"
    cat "$dir/err"
    failed=1
  else
    echo "ok   $name: $(cat "$dir/err")"
  fi
}

# Memory before the check: 4 million nodes in an 8 MB study (1.9 GB as a yaml-cpp tree).
{ echo "base: x.yaml"; printf 'vary:\n  seed: ['; for ((i = 0; i < 400000; ++i)); do printf '1,2,3,4,5,6,7,8,9,0,'; done; echo '0]'; } > "$dir/big.yaml"
expect yaml-nodes "big.yaml: more than 100000 YAML nodes" -- vary "$dir/big.yaml" --out "$dir/out"
expect yaml-nodes-run "big.yaml: more than 100000 YAML nodes" -- run "$dir/big.yaml" --out "$dir/out"

# Type errors: a key that is a list, a mapping where a number belongs (file, key, line).
printf 'name: x\nrun:\n  ? [a, b]\n  : 3\n' > "$dir/key.yaml"
expect yaml-key "key.yaml: run: expected a key name, got \[a, b\] \(line 3\)" -- run "$dir/key.yaml" --out "$dir/out"
printf 'name: x\nvision:\n  noise_sigma: {a: 1}\n' > "$dir/type.yaml"
expect yaml-type "type.yaml: vision.noise_sigma: expected a finite number, got \{a: 1\} \(line 3\)" -- run "$dir/type.yaml" --out "$dir/out"
# A NUL and a line break in a value stay on the one line.
printf 'name: x\nfoo: "a\\0b\\nc"\n' > "$dir/nul.yaml"
expect nul-byte 'nul.yaml: foo: unknown key \(value .a\\0b\\nc.\)' -- run "$dir/nul.yaml" --out "$dir/out"

# Paths that are not files say what they are.
mkfifo "$dir/fifo.yaml"
expect fifo "fifo.yaml: is a FIFO, expected a regular file" -- run "$dir/fifo.yaml" --out "$dir/out"
expect folder "is a directory, expected a regular file" -- run "$dir" --out "$dir/out"
printf 'initial: {paper_case: [10, 10, 30]}\nrobot: {model: %s}\n' "$dir/fifo.yaml" > "$dir/robot-fifo.yaml"
expect robot-fifo "robot-fifo.yaml: robot.model: .*fifo.yaml: is a FIFO" -- run "$dir/robot-fifo.yaml" --out "$dir/out"

# Images past the bounds: a camera side, and the memory of a frame with its samples.
cam() { printf 'image_width: %s\nimage_height: %s\ncamera_matrix: {rows: 3, cols: 3, data: [800, 0, 320, 0, 800, 240, 0, 0, 1]}\n' "$1" "$2" > "$dir/$3"; }
cam 16384 16384 cam-huge.yaml
printf 'initial: {paper_case: [10, 10, 30]}\nvision: {camera: %s}\n' "$dir/cam-huge.yaml" > "$dir/huge.yaml"
expect camera-side "cam-huge.yaml: image_width: expected at most 8192 pixels, got 16384" -- run "$dir/huge.yaml" --out "$dir/out"
cam 4096 4096 cam-4k.yaml
printf 'initial: {paper_case: [10, 10, 30]}\nvision: {camera: %s, msaa: 8}\n' "$dir/cam-4k.yaml" > "$dir/4k.yaml"
expect frame-memory "4k.yaml: vision.camera: .*cam-4k.yaml: a 4096 x 4096 image with msaa 8 needs about 1024 MiB" -- run "$dir/4k.yaml" --out "$dir/out"

# A mesh of a million triangles, counted before assimp builds it.
mkdir -p "$dir/target"
cp "$src/assets/targets/circle-grid/target.yaml" "$src/assets/targets/circle-grid/texture.png" "$dir/target/"
{ echo "v 0 0 0"; echo "v 1 0 0"; echo "v 0 1 0"; echo "vt 0 0"; for ((i = 0; i < 250000; ++i)); do echo "f 1/1 2/1 3/1"; done; } > "$dir/target/plate.obj"
expect mesh-faces "plate.obj:200005: more than 200000 vertices or 200000 triangles" -- render --target "$dir/target" --case 10,10,30 --out "$dir/out"

# A target's stated symmetry: at most 4 angles (the quarter-turns), named with file and key.
mkdir -p "$dir/symtarget"
cp "$src/assets/targets/circle-grid/plate.obj" "$src/assets/targets/circle-grid/texture.png" "$dir/symtarget/"
{ grep -v '^symmetry:' "$src/assets/targets/circle-grid/target.yaml"; printf 'symmetry: ['; for ((i = 0; i < 20000; ++i)); do printf '0, '; done; echo '180]'; } > "$dir/symtarget/target.yaml"
expect target-symmetry "symtarget/target.yaml: symmetry: expected at most 4 angles \(0, 90, 180, 270 degrees\), got 20001" -- render --target "$dir/symtarget" --case 10,10,30 --out "$dir/out"

# Unbounded work: a physics step that makes a tick 20000 MuJoCo steps.
printf 'initial: {paper_case: [10, 10, 30]}\nrobot: {physics_step: 1.0e-7}\n' > "$dir/step.yaml"
expect physics-step "step.yaml: robot.physics_step: a step of 1e-07 s is 20000 MuJoCo steps" -- run "$dir/step.yaml" --out "$dir/out"

# visibility studies: the pose count before any draw, and a set no draw can fill; a strategy
# by its name, and the camera that bounds the features by its key.
printf 'base: %s\nstrategies: [none]\nrandom: {count: 1000000000}\n' "$src/assets/scenarios/paper.yaml" > "$dir/vis-count.yaml"
expect visibility-count "vis-count.yaml: random.count: expected 1 to 10000 poses, got 1000000000" -- visibility "$dir/vis-count.yaml" --out "$dir/out"
printf 'base: %s\nstrategies: [none]\npaper_cases: none\nrandom: {count: 3, in_view_px: 900}\n' "$src/assets/scenarios/paper.yaml" > "$dir/vis-view.yaml"
expect visibility-draws "vis-view.yaml: random: only 0 of 3 poses in view \(in_view_px 900\) after 3000 draws" -- visibility "$dir/vis-view.yaml" --out "$dir/out"
printf 'initial: {paper_case: [10, 10, 30]}\ncontrol: {visibility: wall}\n' > "$dir/vis-name.yaml"
expect visibility-name "vis-name.yaml: control.visibility: expected none, switched, hybrid or barrier, got 'wall'" -- run "$dir/vis-name.yaml" --out "$dir/out"
printf 'initial: {paper_case: [10, 10, 30]}\ncontrol: {visibility: barrier, visibility_camera: %s}\n' "$dir/fifo.yaml" > "$dir/vis-cam.yaml"
expect visibility-camera "vis-cam.yaml: control.visibility_camera: .*fifo.yaml: is a FIFO" -- run "$dir/vis-cam.yaml" --out "$dir/out"

# vary: variants x their size (300 variants of a 1 MB scenario).
{ echo "initial: {paper_case: [10, 10, 30]}"; for ((i = 0; i < 20000; ++i)); do echo "# padding padding padding padding padding padding"; done; } > "$dir/padded.yaml"
{ echo "base: padded.yaml"; printf 'vary:\n  run.max_time_s: ['; for ((i = 1; i < 300; ++i)); do printf '%d, ' "$i"; done; echo '300]'; } > "$dir/wide.yaml"
expect vary-bytes "wide.yaml: vary: 300 variants of .* bytes of scenario and overrides each \(on average\) are more than 64 MiB" -- vary "$dir/wide.yaml" --out "$dir/out"

exit $failed
