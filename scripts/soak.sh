#!/usr/bin/env bash
# Soak test of the distributed service (bounded; not in the default CI): `spirl run` on the
# demo maze for SOAK_SECONDS (default 600) while actors, once the learner and once the
# replay are SIGKILLed at random seeded times (SOAK_SEED) and restarted by the supervisor;
# RSS and the replay's stats are sampled throughout and checked at the end
# (tests/soak/soak.py says what is checked; docs/reliability.md has the figures).
#   scripts/soak.sh                       # builds build-soak/spirl (Release) when missing
#   SOAK_SECONDS=120 SOAK_SEED=3 scripts/soak.sh
#   SPIRL=build/spirl scripts/soak.sh     # use another build
# Outputs in SOAK_RUN_DIR (default /tmp/spirl-soak-s<seed>): soak_samples.csv,
# soak_kills.csv, soak_summary.json, the daemons' logs. Exit status 1 when a check fails.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -z "${SPIRL:-}" ]; then
  export SPIRL=build-soak/spirl
  if [ ! -x "$SPIRL" ]; then
    cmake -S . -B build-soak -DCMAKE_BUILD_TYPE=Release -DSPIRL_BUILD_TESTS=OFF -DSPIRL_BUILD_BENCH=OFF >/dev/null
    nice -n 5 cmake --build build-soak -j "${JOBS:-2}" --target spirl
  fi
fi
exec python3 tests/soak/soak.py
