#!/usr/bin/env bash
# Regenerates every benchmark table and figure (docs/benchmarks.md):
#   bash tools/reproduce_benchmarks.sh            # full runs -> results/<suite>-<robot>/ and results/README.md
#   bash tools/reproduce_benchmarks.sh --quick    # a few problems per suite (smoke test) -> /tmp/vcmp-bench-quick
# Options: --build DIR (default build; the vcmp target is built first unless --no-build), --vcmp EXE (use this
#          executable, no build), --out DIR,
#          --only a,b,c (run names below, e.g. plane-builtin,maze-builtin), --vcmp-only (skip the OMPL planners),
#          --sweep (also re-run the OMPL delta/range sweep into OUT/ompl-sweep/), --commit HASH (the commit the
#          executable was built from, for meta.json; default: this checkout's HEAD).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
build=build vcmp="" commit="" out="" quick=0 only="" vcmp_only=0 sweep=0 do_build=1
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) quick=1 ;;
    --build) build=$2; shift ;;
    --vcmp) vcmp=$2; do_build=0; shift ;;
    --out) out=$2; shift ;;
    --only) only=$2; shift ;;
    --vcmp-only) vcmp_only=1 ;;
    --sweep) sweep=1 ;;
    --commit) commit=$2; shift ;;
    --no-build) do_build=0 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) echo "reproduce_benchmarks.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
[ -n "$out" ] || { if [ $quick = 1 ]; then out=/tmp/vcmp-bench-quick; else out=results; fi; }
if [ $do_build = 1 ]; then
  [ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build "$build" -j"$(nproc)" --target vcmp_cli
fi
[ -n "$vcmp" ] || vcmp=$(find "$build" -maxdepth 3 -type f -name vcmp -perm -u+x | head -1)
[ -n "$vcmp" ] || { echo "reproduce_benchmarks.sh: no vcmp executable under $build" >&2; exit 2; }
shared=${VCMP_SHARED_DIR:-$(cd "$root/.." && pwd)/shared}
spherized=(--robot "$shared/robots/panda/panda_spherized.urdf" --srdf "$shared/robots/panda/panda.srdf")
if [ -z "$commit" ]; then
  commit=$(git rev-parse --short=12 HEAD 2>/dev/null || echo unknown)
  git diff --quiet HEAD -- src include apps baseline 2>/dev/null || commit="$commit (with uncommitted changes)"
fi
mkdir -p "$out"

# name | bench arguments | OMPL planners | OMPL extra arguments (timeout, subset)
# Timeouts: vcmp 10 s (maze 5 s); OMPL 10 s for plane/line problems, 30 s for the maze and the whole-body tasks.
if [ $quick = 1 ]; then
  runs=(
    "plane-builtin|--suite plane --limit 3 --timeout 1|ompl|"
    "maze-builtin|--suite maze --limit 1 --timeout 1|ompl|"
    "pp-builtin|--suite pp --limit 2 --timeout 1|ompl|"
    "bimanual|--suite bimanual --seeds 1 --timeout 1 --planners-extra vcmp-one-stage|ompl|"
  )
else
  # Most important first. OMPL: 10 s per plane/line problem; maze and whole-body 30 s on a documented prefix
  # (--baseline-limit). The builtin line/plane runs: 3 vcmp seeds and 3 OMPL runs per problem (with one OMPL run
  # per problem its median moves by up to 1.9x between base seeds; docs/benchmarks.md, "Job order"). maze-seeds10: vcmp 10 seeds per problem on the first 20 maze problems (OMPL once each),
  # without simplification so that vcmp's cpu_time_ns covers planning only (docs/benchmarks.md).
  runs=(
    "plane-builtin|--suite plane --timeout 10 --seeds 3|ompl,ompl-vcmp-projection|--baseline-seeds 3"
    "maze-builtin|--suite maze --timeout 5|ompl|--baseline-timeout 30 --baseline-limit 20"
    "maze-seeds10|--suite maze --limit 20 --seeds 10 --timeout 3 --set simplify=false|ompl|--baseline-timeout 30 --baseline-limit 20"
    "bimanual|--suite bimanual --seeds 30 --timeout 10 --planners-extra vcmp-one-stage|ompl|--baseline-timeout 30 --baseline-limit 3"
    "humanoid|--suite humanoid --seeds 30 --timeout 10 --planners-extra vcmp-one-stage|ompl|--baseline-timeout 30 --baseline-limit 2"
    "plane-spherized|--suite plane --timeout 10 ${spherized[*]}|ompl|"
    "pp-builtin|--suite pp --timeout 10 --seeds 3|ompl|--baseline-seeds 3"
    "lp-builtin|--suite lp --timeout 10 --seeds 3|ompl|--baseline-seeds 3"
    "plane_ko-builtin|--suite plane --keep-orientation --timeout 10|ompl|--baseline-limit 20"
    "ppo-builtin|--suite ppo --timeout 10 --seeds 3|ompl|--baseline-seeds 3"
    "lpo-builtin|--suite lpo --timeout 10 --seeds 3|ompl|--baseline-seeds 3"
    "maze-spherized|--suite maze --timeout 5 ${spherized[*]}|ompl|--baseline-timeout 30 --baseline-limit 20"
    "pp-spherized|--suite pp --timeout 10 ${spherized[*]}|ompl|"
    "lp-spherized|--suite lp --timeout 10 ${spherized[*]}|ompl|"
    "ppo-spherized|--suite ppo --timeout 10 ${spherized[*]}|ompl|"
    "lpo-spherized|--suite lpo --timeout 10 ${spherized[*]}|ompl|"
  )
fi

for entry in "${runs[@]}"; do
  IFS='|' read -r name args ompl ompl_args <<<"$entry"
  if [ -n "$only" ] && [[ ",$only," != *",$name,"* ]]; then continue; fi
  planners=vcmp
  # shellcheck disable=SC2206
  a=($args)
  b=()
  for ((i = 0; i < ${#a[@]}; i++)); do
    if [ "${a[i]}" = --planners-extra ]; then planners="$planners,${a[i + 1]}"; i=$((i + 1)); else b+=("${a[i]}"); fi
  done
  if [ $vcmp_only = 0 ] && [ -n "$ompl" ]; then
    planners="$planners,$ompl"
    # shellcheck disable=SC2206
    b+=($ompl_args)
  fi
  echo "== $name: vcmp bench ${b[*]} --planners $planners (load average $(cut -d' ' -f1-3 /proc/loadavg))" >&2
  rm -rf "${out:?}/$name"
  "$vcmp" bench "${b[@]}" --planners "$planners" -o "$out/$name" --meta "commit=$commit" --meta "run=$name" >/dev/null
done
if [ $sweep = 1 ]; then
  if [ $quick = 1 ]; then
    python3 tools/ompl_sweep.py --vcmp "$vcmp" --suites plane --limit 2 --timeout 1 --deltas 0.1 --ranges 1 -o "$out/ompl-sweep"
  else
    python3 tools/ompl_sweep.py --vcmp "$vcmp" -o "$out/ompl-sweep"
  fi
fi
python3 tools/results_index.py "$out"
echo "tables and figures in $out/ (index: $out/README.md)" >&2
