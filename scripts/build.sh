#!/usr/bin/env bash
# Configures and builds vcmp (library, CLI, tests) into ${VCMP_BUILD_DIR:-build}.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${VCMP_BUILD_DIR:-build}
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j"$(nproc)"
