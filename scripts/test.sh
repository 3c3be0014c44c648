#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, runs every test with ctest.
# Extra arguments go to ctest, e.g. -L common or -R Gradient.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j "$(nproc)" "$@"
