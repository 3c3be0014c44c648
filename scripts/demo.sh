#!/usr/bin/env bash
# The README's main-job command: installs what is missing, builds, and runs the main job on
# the built-in default (see README "Quick start" for what that currently is).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
exec build/spirl run "$@"
