#!/usr/bin/env bash
# Style: every tracked C++ file as the project's .clang-format (Google based) would write it.
# Prints the files that differ and exits 1 if any does. `scripts/check-format.sh --fix`
# rewrites them in place.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files '*.cc' '*.h')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
bad=()
for f in "${files[@]}"; do
  clang-format --dry-run -Werror "$f" >/dev/null 2>&1 || bad+=("$f")
done
if [ ${#bad[@]} -gt 0 ]; then
  printf 'not clang-formatted: %s\n' "${bad[@]}"
  echo "check-format: ${#bad[@]} of ${#files[@]} files differ (scripts/check-format.sh --fix)"
  exit 1
fi
echo "check-format: ${#files[@]} files clean"
