#!/usr/bin/env bash
# Installs missing dependencies, then configures and builds spirl into build/ (or $BUILD_DIR).
# Extra arguments go to cmake's configure step, e.g. -DSPIRL_ARCH=x86-64-v3 (the default, auto,
# targets this machine: x86-64-v4 where it has AVX-512, README "Building by hand"); TARGET=spirl builds
# only the command-line tool (no tests or benchmarks).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" | sed -n 's/^-- spirl: /build.sh: /p'
cmake --build "$BUILD_DIR" -j "$(nproc)" ${TARGET:+--target "$TARGET"}
