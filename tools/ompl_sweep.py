#!/usr/bin/python3
"""Sweep of OMPL's ProjectedStateSpace delta and RRTConnect range per suite (docs/benchmarks.md).

For each suite, runs `vcmp bench --planners ompl --ompl-delta D --ompl-range R` on the first N problems (whole-body
suites: every task, the first N seeds) for every (D, R) of the grid, and writes OUT/sweep.json and OUT/sweep.md:
per cell the valid successes, the median and mean planning time of the successes, and the total time with every
failure counted at the timeout. The chosen cell has the most valid successes, then the smallest total time.

Example: tools/ompl_sweep.py --vcmp build/vcmp --suites plane,lp,pp --limit 10 --timeout 2 -o results/ompl-sweep
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run_cell(args, suite, delta, rng, tmp):
    out = os.path.join(tmp, f"{suite}-{delta}-{rng}")
    cmd = [args.vcmp, "bench", "--planners", "ompl", "--timeout", str(args.timeout), "--ompl-delta", str(delta),
           "--ompl-range", str(rng), "--seed", str(args.seed), "-o", out] + args.ompl_args.split()
    name = suite
    if suite.endswith("+ko"):
        name = suite[:-3]
        cmd.append("--keep-orientation")
    cmd += ["--suite", name]
    if name in ("bimanual", "humanoid"):
        cmd += ["--seeds", str(args.seeds)]
    else:
        cmd += ["--first", str(args.first), "--limit", str(args.limit)]
    env = dict(os.environ, VCMP_TOOLS_DIR="/nonexistent")  # no per-cell report
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    with open(os.path.join(out, "results.jsonl")) as f:
        recs = [json.loads(line) for line in f if line.strip()]
    good = [r["planning_time_ns"] / 1e6 for r in recs if r["solved"] and r["valid"]]
    invalid = sum(1 for r in recs if r["solved"] and not r["valid"])
    total = sum(good) + (len(recs) - len(good)) * args.timeout * 1e3
    return {"delta": delta, "range": rng, "attempted": len(recs), "valid": len(good), "invalid_paths": invalid,
            "median_ms": statistics.median(good) if good else None, "mean_ms": statistics.mean(good) if good else None,
            "total_s": total / 1e3}


def fmt(v):
    return "—" if v is None else f"{v:.3g}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--vcmp", required=True, help="the vcmp executable")
    ap.add_argument("--suites", default="plane,plane+ko,lp,lpo,pp,ppo,maze,bimanual,humanoid",
                    help="comma-separated; NAME+ko: with --keep-orientation")
    ap.add_argument("--deltas", default="0.05,0.1,0.2")
    ap.add_argument("--ranges", default="0.5,1,2")
    ap.add_argument("--limit", type=int, default=10, help="N problems of each Panda suite")
    ap.add_argument("--first", type=int, default=0, help="index of the first problem (the files are ordered by bin)")
    ap.add_argument("--seeds", type=int, default=3, help="whole-body suites: seeds per task")
    ap.add_argument("--timeout", type=float, default=2.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--ompl-args", default="", help="extra bench arguments per cell, e.g. '--ompl-lambda 5 --ompl-interpolation stock'")
    ap.add_argument("-o", "--out", required=True)
    ap.add_argument("--report-only", action="store_true", help="rewrite OUT/sweep.md from OUT/sweep.json")
    args = ap.parse_args()
    deltas = [float(x) for x in args.deltas.split(",")]
    ranges = [float(x) for x in args.ranges.split(",")]
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "sweep.json")
    data = {}
    if os.path.exists(path):  # keep earlier suites; re-run only the ones asked for
        with open(path) as f:
            data = json.load(f)
    with open("/proc/loadavg") as f:
        load = " ".join(f.read().split()[:3])
    with tempfile.TemporaryDirectory() as tmp:
        for suite in [] if args.report_only else args.suites.split(","):
            cells = []
            for d in deltas:
                for r in ranges:
                    c = run_cell(args, suite, d, r, tmp)
                    cells.append(c)
                    print(f"{suite} delta {d} range {r}: {c['valid']}/{c['attempted']} valid, median {fmt(c['median_ms'])} ms, "
                          f"total {c['total_s']:.2f} s", file=sys.stderr)
            best = min(cells, key=lambda c: (-c["valid"], c["total_s"]))
            note = ""
            if best["valid"] == 0:  # nothing solved: keep the reference setting
                best = next((c for c in cells if (c["delta"], c["range"]) == (0.1, 1.0)), best)
                note = "no cell solved any problem; the reference setting (delta 0.1, range 1) is kept"
            data[suite] = {"cells": cells, "chosen": {"delta": best["delta"], "range": best["range"]}, "note": note,
                           "limit": args.seeds if suite in ("bimanual", "humanoid") else args.limit,
                           "first": 0 if suite in ("bimanual", "humanoid") else args.first,
                           "timeout_s": args.timeout, "load_average_start": load}
            with open(path, "w") as f:
                json.dump(data, f, indent=2)
    lines = ["# OMPL delta/range sweep", "",
             "ProjectedStateSpace delta x RRTConnect range; per cell: valid successes, median / mean planning time of the "
             "successes, total time with failures counted at the timeout. Chosen: most valid successes, then least total time.",
             "Run by tools/ompl_sweep.py (docs/benchmarks.md).",
             ""]
    for suite, d in data.items():
        best = max(c["valid"] for c in d["cells"])
        if best == 0 and not d.get("note"):
            d["chosen"] = {"delta": 0.1, "range": 1.0}
            d["note"] = "no cell solved any problem; the reference setting (delta 0.1, range 1) is kept"
        what = (f"first {d['limit']} seeds of each task" if suite in ("bimanual", "humanoid")
                else f"problems {d.get('first', 0)} to {d.get('first', 0) + d['limit'] - 1}")
        lines += [f"## {suite} ({what}, timeout {d['timeout_s']} s, load average {d['load_average_start']})", "",
                  "| delta | range | valid | invalid paths | median ms | mean ms | total s |", "|---|---|---|---|---|---|---|"]
        for c in d["cells"]:
            mark = " **(chosen)**" if (c["delta"], c["range"]) == (d["chosen"]["delta"], d["chosen"]["range"]) else ""
            lines.append(f"| {c['delta']} | {c['range']}{mark} | {c['valid']}/{c['attempted']} | {c['invalid_paths']} | "
                         f"{fmt(c['median_ms'])} | {fmt(c['mean_ms'])} | {c['total_s']:.2f} |")
        if d.get("note"):
            lines += ["", d["note"] + "."]
        lines.append("")
    with open(path, "w") as f:
        json.dump(data, f, indent=2)
    with open(os.path.join(args.out, "sweep.md"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
