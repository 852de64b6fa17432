#!/usr/bin/env bash
# Builds everything and runs the whole test suite (ctest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --test-dir "${VCMP_BUILD_DIR:-build}" --output-on-failure -j"$(nproc)"
