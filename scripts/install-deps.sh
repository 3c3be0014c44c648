#!/usr/bin/env bash
# Installs the Debian bookworm packages spirl needs to build, test and plot. Idempotent:
# installs only what is missing, and does nothing (no apt, no root) when all are present.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config
  libeigen3-dev libmujoco-dev libqhull-dev libgl-dev
  libzmq3-dev cppzmq-dev libsodium-dev
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-yaml python3-zmq python3-protobuf
)
# Off-screen rendering (`spirl render-blocks`): libEGL with Mesa's EGL and software GL,
# loaded at run time (dlopen), so the build itself needs none of them.
RENDER_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri)
PACKAGES+=("${RENDER_PACKAGES[@]}")
# Extra packages for one caller, e.g. EXTRA_PACKAGES="clang libclang-rt-14-dev" for the fuzzer.
read -r -a extra <<< "${EXTRA_PACKAGES:-}"
PACKAGES+=("${extra[@]}")

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: need root (or sudo) to apt-get install: ${missing[*]}" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
