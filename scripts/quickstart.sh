#!/usr/bin/env bash
# Fresh machine to first plan: installs the Debian packages, builds, and runs `vcmp demo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
./build/vcmp demo
