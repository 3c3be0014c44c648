#!/usr/bin/env bash
# Installs missing dependencies, then configures and builds spirl into build/ (or $BUILD_DIR).
# Extra arguments go to cmake's configure step, e.g. -DSPIRL_NATIVE=ON; TARGET=spirl builds
# only the command-line tool (no tests or benchmarks).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)" ${TARGET:+--target "$TARGET"}
