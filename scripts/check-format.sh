#!/usr/bin/env bash
# Fails when a tracked C++ file differs from what clang-format (.clang-format) makes of it,
# listing the files; `scripts/check-format.sh --fix` rewrites them in place instead.
# Needs clang-format (Debian: clang-format, installed by EXTRA_PACKAGES=clang-format
# scripts/install-deps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format >/dev/null || { echo "check-format: clang-format is not installed" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.h' '*.cc')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  echo "check-format: formatted ${#files[@]} files"
  exit 0
fi
# One clang-format process for every file (a process per file costs minutes); it names each
# line that would change as FILE:LINE:COL: error: ... [-Wclang-format-violations].
if ! report=$(clang-format --dry-run -Werror "${files[@]}" 2>&1); then
  mapfile -t bad < <(printf '%s\n' "$report" | sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*clang-format-violations.*/\1/p' | sort -u)
  printf 'check-format: not formatted: %s\n' "${bad[@]}"
  echo "check-format: ${#bad[@]} of ${#files[@]} files differ; run scripts/check-format.sh --fix"
  exit 1
fi
echo "check-format: all ${#files[@]} files formatted ($(clang-format --version | head -n 1))"
