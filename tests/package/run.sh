#!/usr/bin/env bash
# Installs the built project into a scratch prefix, builds tests/package/consumer against it with
# find_package(vcmp), runs it, and checks the Panda flange at zero, (0.088, 0, 0.926).
set -euo pipefail
build_dir=$1
source_dir=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build_dir" --prefix "$work/prefix" >/dev/null
cmake -S "$source_dir/consumer" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/build" >/dev/null
out=$("$work/build/consumer")
echo "$out"
[ "$out" = "flange 0.0880 0.0000 0.9260" ] || { echo "unexpected output: $out" >&2; exit 1; }
