#!/usr/bin/env python3
"""Planner-settings sweep on the whole-body tasks (bimanual iiwa, Digit), interleaved.

Builds tools/whole_body_sweep.cpp against a build directory's libvcmp.a (the compile flags are taken
from that build's own vcmp_cli command line), runs every configuration on every seed in turn (order
rotated per seed) and prints, per task and configuration: success and validity (path check and
quasi-static check on both paths), mean thread CPU time per plan (min over --reps repetitions of a
seed, planned without simplification), mean wall planning time and simplification time of the
checked run, mean iterations and nodes, and the CPU-time ratio to the first configuration
(sum over the same seeds). Iterations and nodes do not depend on the load; CPU time much less than
wall time does (the machine is shared).

  python3 tools/whole_body_sweep.py --build build --tasks bimanual \\
      --config base= --config r075=range=0.75 --seeds 30 --reps 2 [--jsonl out.jsonl]

--tasks: bimanual, humanoid, or comma-separated file stems of examples/whole_body (digit_top_to_bottom).
Run under `taskset -c 1` (the driver is single-threaded).
"""
import argparse
import json
import os
import shlex
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SUITES = {
    "bimanual": ["bimanual_top_to_middle", "bimanual_middle_to_bottom", "bimanual_bottom_to_top"],
    "humanoid": ["digit_standing_to_top", "digit_top_to_bottom", "digit_bottom_to_middle", "digit_middle_to_top"],
}


def build_driver(build):
    exe = os.path.join(build, "whole_body_sweep")
    src = os.path.join(HERE, "whole_body_sweep.cpp")
    lib = os.path.join(build, "libvcmp.a")
    if os.path.exists(exe) and os.path.getmtime(exe) > max(os.path.getmtime(src), os.path.getmtime(lib)):
        return exe
    cmds = subprocess.run(["ninja", "-C", build, "-t", "commands", "vcmp_cli"], capture_output=True, text=True,
                          check=True).stdout.splitlines()
    compile_cmd = next(c for c in cmds if "cmd_bench.cpp" in c and " -c " in c)
    link_cmd = cmds[-1]
    args = shlex.split(compile_cmd)
    flags = []
    for prev, a in zip(args[:-1], args[1:]):
        if a.startswith(("-D", "-I", "-O", "-march", "-std", "-isystem")) or prev == "-isystem":
            flags.append(a)
    # the link line: everything after "-o vcmp" (libraries)
    largs = shlex.split(link_cmd.split("&&")[1])
    libs = largs[largs.index("vcmp") + 1:] if "vcmp" in largs else []
    libs = [l if os.path.isabs(l) or l.startswith("-") else os.path.join(build, l) for l in libs]
    cmd = [args[0]] + flags + [src, "-o", exe] + libs
    print("building", exe, file=sys.stderr)
    subprocess.run(cmd, check=True)
    return exe


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--tasks", default="bimanual")
    ap.add_argument("--config", action="append", default=[], help="NAME=key=value,key=value (NAME= : the file's settings)")
    ap.add_argument("--seeds", type=int, default=30)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--jsonl", help="also write every plan's record here")
    o = ap.parse_args()
    if not o.config:
        o.config = ["base="]
    stems = []
    for t in o.tasks.split(","):
        stems += SUITES.get(t, [t])
    exe = build_driver(os.path.abspath(o.build))
    cmd = [exe, "--seeds", str(o.seeds), "--first-seed", str(o.first_seed), "--reps", str(o.reps)]
    for s in stems:
        cmd += ["--task", os.path.join(ROOT, "examples", "whole_body", s + ".json")]
    for c in o.config:
        cmd += ["--config", c]
    with open("/proc/loadavg") as f:
        load0 = f.read().split()[:3]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(out.stderr)
    with open("/proc/loadavg") as f:
        load1 = f.read().split()[:3]
    recs = [json.loads(l) for l in out.stdout.splitlines() if l.strip()]
    if o.jsonl:
        with open(o.jsonl, "w") as f:
            f.write(out.stdout)
    names = [c.split("=", 1)[0] for c in o.config]
    print(f"load average {' '.join(load0)} -> {' '.join(load1)}; seeds {o.first_seed}..{o.first_seed + o.seeds - 1}, "
          f"reps {o.reps}")
    print("| task | config | valid | cpu mean ms | cpu ratio | wall mean ms | simplify ms | iterations | nodes | cost |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for task in dict.fromkeys(r["task"] for r in recs):
        per = {}
        for n in names:
            by_seed = {}
            for r in recs:
                if r["task"] == task and r["config"] == n:
                    by_seed.setdefault(r["seed"], []).append(r)
            per[n] = by_seed

        def cpu_of(v):
            timed = [r["cpu_ms"] for r in v if r["rep"] > 0] or [r["cpu_ms"] for r in v]
            return min(timed)

        base = per[names[0]]
        for n in names:
            by_seed = per[n]
            first = [next(r for r in v if r["rep"] == 0) for v in by_seed.values()]
            for v in by_seed.values():
                if len({r["iterations"] for r in v}) != 1:
                    print(f"warning: {task} {n} seed {v[0]['seed']}: iterations differ between repetitions", file=sys.stderr)
            valid = sum(1 for r in first if r.get("valid"))
            cpu = {s: cpu_of(v) for s, v in by_seed.items()}
            common = [s for s in cpu if s in base]
            ratio = sum(cpu[s] for s in common) / max(1e-12, sum(cpu_of(base[s]) for s in common))
            mean = lambda key: statistics.mean(r[key] for r in first)
            solved = [r for r in first if r["solved"]]
            cost = statistics.mean(r["cost"] for r in solved) if solved else 0
            print(f"| {task[:-5]} | {n} | {valid}/{len(first)} | {statistics.mean(cpu.values()):.2f} | {ratio:.2f} | "
                  f"{mean('wall_ms'):.2f} | {mean('simplify_ms'):.2f} | {mean('iterations'):.1f} | {mean('nodes'):.1f} | "
                  f"{cost:.2f} |")


if __name__ == "__main__":
    main()
