#!/usr/bin/env bash
# Installs every Debian package vcmp needs (idempotent; Debian's packages only).
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config clang-14 clang-format-14
  libxsimd-dev libeigen3-dev liburdfdom-dev libtinyxml2-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libompl-dev libkdl-parser-dev liborocos-kdl-dev libdart-dev libdart-utils-urdf-dev libfcl-dev
  pybind11-dev python3-dev python3-numpy python3-matplotlib
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
