#!/usr/bin/python3
"""Summarizes a `vcmp bench` run: DIR/results.jsonl -> DIR/summary.json, DIR/report.md, DIR/cdf.png, DIR/cdf.svg.

Each record of results.jsonl has at least: suite, planner, index, obstacles, solved, valid, planning_time_ns,
iterations, path_cost, simplified_cost. A run counts as a success only when it is solved and its path is valid.
Records of whole-body suites also have a task (the group is "suite/task", the index is the seed number); the
speed-ups compare runs with the same group and index that both planners solved.

Speed-ups (summary.json keys, planner X against the reference R, over the problems = (group, index) both solved):
- speedup_of_reference_median = median over those problems of X's time / median over them of R's time (a ratio of
  medians), speedup_of_reference_mean = mean of X's / mean of R's (a ratio of means);
- speedup_per_problem_median = the median over those problems of X's time / R's time on the same problem.
A planner with several runs of one problem (`vcmp bench --seeds N` on the Panda suites: N vcmp runs per problem,
one OMPL run) enters with its per-problem time = the mean over its successful runs of that problem; a problem
counts as solved by it when at least one run succeeded (reference_runs_failed_on_both counts the reference's
failed runs on the problems compared).
With several runs per problem, the reference's rows also split its runs by order (summary key runs_by_order):
"first" is each problem's first run (repeat 0: it follows the previous problem's runs, their path checks and this
problem's loading), "later" the others (each follows a plan of the same problem; their seeds differ from the first
run's, so the split shows the seeds' spread as well as the caches'). The other planners' rows then carry cpu_speedup_by_reference_runs: the three CPU speed-ups with the
reference's per-problem times taken from its first runs only, or from its later runs only.
Records with cpu_time_ns (thread CPU time of the planning_time_ns interval: vcmp's planning, OMPL's solve(); records
before 2026-12-18: vcmp's whole plan() call)
also give cpu_median_ms / cpu_mean_ms per row and the three speed-ups on CPU time (cpu_speedup_* keys). On a loaded
machine wall time inflates long runs more than short ones (a 0.1 ms run rarely loses the core, a 1 s run loses it
in proportion to the load), so wall-time ratios between a fast and a slow planner grow with the load.
"""
import argparse
import json
import math
import os
import sys
from collections import defaultdict


def percentile(sorted_values, p):
    if not sorted_values:
        return None
    k = (len(sorted_values) - 1) * p
    lo, hi = math.floor(k), math.ceil(k)
    return sorted_values[lo] + (sorted_values[hi] - sorted_values[lo]) * (k - lo)


def std(values):
    if len(values) < 2:
        return None
    m = sum(values) / len(values)
    return math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1))


def stats(times_ms):
    t = sorted(times_ms)
    if not t:
        return {"mean_ms": None, "std_ms": None, "q1_ms": None, "median_ms": None, "q3_ms": None, "p95_ms": None}
    return {
        "mean_ms": sum(t) / len(t),
        "std_ms": std(t),
        "q1_ms": percentile(t, 0.25),
        "median_ms": percentile(t, 0.5),
        "q3_ms": percentile(t, 0.75),
        "p95_ms": percentile(t, 0.95),
    }


def load(path):
    records = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError as e:
                sys.exit(f"{path}:{n}: not JSON: {e}")
    return records


def ok(r):
    return bool(r.get("solved")) and bool(r.get("valid"))


def group_of(r):
    g = r.get("suite", "problems")
    return f"{g}/{r['task']}" if r.get("task") else g


def obstacle_bins(records):
    """The records' obstacle counts, sorted; None (a record without a count) last."""
    return sorted({r.get("obstacles", 0) for r in records}, key=lambda b: (b is None, b or 0))


def in_order(r, order):
    """Whether record r is among a problem's "first" runs (repeat 0 or none) or its "later" ones."""
    return (r.get("repeat", 0) == 0) == (order == "first")


def per_problem(records, key="planning_time_ns", runs=None):
    """index -> (mean of key in ns over the successful runs, successful runs, runs); runs: "first" (repeat 0) or
    "later" (repeat > 0) keeps only those runs."""
    by = defaultdict(list)
    for r in records:
        if runs is None or in_order(r, runs):
            by[r["index"]].append(r)
    out = {}
    for i, rs in by.items():
        good = [r[key] for r in rs if ok(r)]
        out[i] = (sum(good) / len(good) if good else None, len(good), len(rs))
    return out


def speedups(own, ref, both):
    """(ratio of medians, ratio of means, per-problem median) of ref's time over own's, on the problems both."""
    mine = sorted(own[i][0] for i in both)
    theirs = sorted(ref[i][0] for i in both)
    return (percentile(mine, 0.5) / max(percentile(theirs, 0.5), 1), (sum(mine) / len(mine)) / max(sum(theirs) / len(theirs), 1),
            percentile(sorted(own[i][0] / max(ref[i][0], 1) for i in both), 0.5))


def solved_in(table):
    return {i for i, (t, _, _) in table.items() if t is not None}


def summarize(records, reference):
    groups = defaultdict(list)
    for r in records:
        groups[(group_of(r), r["planner"])].append(r)
    suites = sorted({s for s, _ in groups})
    planners = sorted({p for _, p in groups}, key=lambda p: (p != reference, p))
    out = {"reference": reference, "suites": {}}
    for suite in suites:
        rows = []
        bins = obstacle_bins([r for (s, _), rs in groups.items() if s == suite for r in rs])
        for planner in planners:
            rs = groups.get((suite, planner), [])
            if not rs:
                continue
            for b in ["all"] + (bins if len(bins) > 1 else []):
                sel = [r for r in rs if b == "all" or r.get("obstacles", 0) == b]
                good = [r for r in sel if ok(r)]
                row = {"planner": planner, "bin": "unknown" if b is None else b, "attempted": len(sel), "succeeded": len(good),
                       "success_rate": len(good) / len(sel) if sel else 0.0}
                row.update(stats([r["planning_time_ns"] / 1e6 for r in good]))
                has_cpu = bool(good) and all("cpu_time_ns" in r for r in good)
                if has_cpu:
                    c = stats([r["cpu_time_ns"] / 1e6 for r in good])
                    row["cpu_median_ms"], row["cpu_mean_ms"] = c["median_ms"], c["mean_ms"]
                costs = [r.get("simplified_cost") for r in good if r.get("simplified_cost") is not None]
                row["mean_simplified_cost"] = sum(costs) / len(costs) if costs else None
                row["std_simplified_cost"] = std(costs)
                repeated = b == "all" and planner == reference and any(r.get("repeat", 0) > 0 for r in rs)
                if repeated and has_cpu:
                    row["runs_by_order"] = {}
                    for order in ("first", "later"):
                        part = [r for r in good if in_order(r, order)]
                        c = stats([r["cpu_time_ns"] / 1e6 for r in part])
                        row["runs_by_order"][order] = {"runs": sum(in_order(r, order) for r in sel),
                                                       "succeeded": len(part), "cpu_median_ms": c["median_ms"],
                                                       "cpu_mean_ms": c["mean_ms"]}
                if planner != reference and (suite, reference) in groups and b == "all":
                    ref = per_problem(groups[(suite, reference)])
                    own = per_problem(rs)
                    both = sorted(i for i, (t, _, _) in own.items() if t is not None and i in ref and ref[i][0] is not None)
                    if both:
                        row["both_solved"] = len(both)
                        (row["speedup_of_reference_median"], row["speedup_of_reference_mean"],
                         row["speedup_per_problem_median"]) = speedups(own, ref, both)
                        row["reference_runs_on_both"] = sum(ref[i][2] for i in both)
                        row["reference_runs_failed_on_both"] = sum(ref[i][2] - ref[i][1] for i in both)
                        ref_rs = [r for r in groups[(suite, reference)] if ok(r)]
                        if has_cpu and ref_rs and all("cpu_time_ns" in r for r in ref_rs):
                            rc, oc = per_problem(groups[(suite, reference)], "cpu_time_ns"), per_problem(rs, "cpu_time_ns")
                            (row["cpu_speedup_of_reference_median"], row["cpu_speedup_of_reference_mean"],
                             row["cpu_speedup_per_problem_median"]) = speedups(oc, rc, both)
                            if any(r.get("repeat", 0) > 0 for r in groups[(suite, reference)]):
                                row["cpu_speedup_by_reference_runs"] = {}
                                for order in ("first", "later"):
                                    rs_order = per_problem(groups[(suite, reference)], "cpu_time_ns", order)
                                    on = sorted(solved_in(rs_order) & solved_in(oc))
                                    if on:
                                        m, a, pp = speedups(oc, rs_order, on)
                                        row["cpu_speedup_by_reference_runs"][order] = {"both_solved": len(on), "median": m, "mean": a,
                                                                                       "per_problem_median": pp}
                rows.append(row)
        out["suites"][suite] = rows
    return out


def fmt(v, digits=3):
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def report_md(summary, meta):
    lines = ["# Benchmark report", ""]
    for k, v in meta.items():
        lines.append(f"- {k}: {v}")
    lines += ["", "Times are planning times of successful runs (solved and re-validated); cost is the simplified path's "
              "joint-space length; std is the sample standard deviation. Speed-ups, on the problems both solved: the "
              f"median (mean) of the other planner's times divided by the median (mean) of {summary['reference']}'s "
              "(ratios of medians and of means), and the median over those problems of the per-problem ratio. "
              "A planner with several runs of a problem (--seeds) enters with its mean over the successful runs.", ""]
    ref = summary["reference"]
    for suite, rows in summary["suites"].items():
        lines += [f"## {suite}", "",
                  "| planner | bin | success | mean ms | std ms | Q1 ms | median ms | Q3 ms | p95 ms | cost (mean ± std) | "
                  f"speed-up of {ref} (median / mean, both solved; per-problem median) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            sp = "—"
            if "both_solved" in r:
                sp = f"{fmt(r['speedup_of_reference_median'])}x / {fmt(r['speedup_of_reference_mean'])}x (n={r['both_solved']})"
                if "speedup_per_problem_median" in r:
                    sp += f"; {fmt(r['speedup_per_problem_median'])}x"
                if r.get("reference_runs_on_both", r["both_solved"]) != r["both_solved"]:
                    sp += f" ({ref}: {r['reference_runs_on_both']} runs, {r['reference_runs_failed_on_both']} failed)"
            cost = "—" if r["mean_simplified_cost"] is None else f"{r['mean_simplified_cost']:.3g} ± {fmt(r['std_simplified_cost'])}"
            lines.append(f"| {r['planner']} | {r['bin']} | {r['succeeded']}/{r['attempted']} ({100 * r['success_rate']:.0f}%) | "
                         f"{fmt(r['mean_ms'])} | {fmt(r['std_ms'])} | {fmt(r['q1_ms'])} | {fmt(r['median_ms'])} | "
                         f"{fmt(r['q3_ms'])} | {fmt(r['p95_ms'])} | {cost} | {sp} |")
        lines.append("")
        cpu_rows = [r for r in rows if r["bin"] == "all" and "cpu_median_ms" in r]
        if cpu_rows:
            lines += ["Thread CPU time of the planning interval (vcmp: planning, as planning_time_ns; OMPL: solve()):", "",
                      f"| planner | CPU median ms | CPU mean ms | CPU speed-up of {ref} (median / mean; per-problem median) |",
                      "|---|---|---|---|"]
            for r in cpu_rows:
                sp = "—"
                if "cpu_speedup_of_reference_median" in r:
                    sp = (f"{fmt(r['cpu_speedup_of_reference_median'])}x / {fmt(r['cpu_speedup_of_reference_mean'])}x; "
                          f"{fmt(r['cpu_speedup_per_problem_median'])}x (n={r['both_solved']})")
                lines.append(f"| {r['planner']} | {fmt(r['cpu_median_ms'])} | {fmt(r['cpu_mean_ms'])} | {sp} |")
            lines.append("")
        order_rows = [r for r in cpu_rows if "runs_by_order" in r]
        if order_rows:
            others = [r for r in cpu_rows if "cpu_speedup_by_reference_runs" in r]
            lines += [f"{ref}'s runs by order: the first run of each problem (after the previous problem's runs, their path "
                      "checks and this problem's loading) and the later ones (each after a plan of the same problem, with "
                      "other seeds). CPU time; speed-ups with only those runs of " + ref + ":", "",
                      "| " + " | ".join(["runs", "succeeded", "CPU median ms", "CPU mean ms"] +
                                        [f"CPU speed-up over {o['planner']} (median / mean; per problem)" for o in others]) + " |",
                      "|---|---|---|---|" + "---|" * len(others)]
            for order in ("first", "later"):
                d = order_rows[0]["runs_by_order"][order]
                cells = []
                for o in others:
                    x = o["cpu_speedup_by_reference_runs"].get(order)
                    cells.append("—" if x is None else
                                 f"{fmt(x['median'])}x / {fmt(x['mean'])}x; {fmt(x['per_problem_median'])}x (n={x['both_solved']})")
                lines.append("| " + " | ".join([order, f"{d['succeeded']}/{d['runs']}", fmt(d['cpu_median_ms']), fmt(d['cpu_mean_ms'])] + cells) +
                             " |")
            lines.append("")
    return "\n".join(lines) + "\n"


def plot(records, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    suites = sorted({group_of(r) for r in records})
    fig, axes = plt.subplots(1, len(suites), figsize=(5.5 * len(suites), 4.2), squeeze=False)
    for ax, suite in zip(axes[0], suites):
        rs = [r for r in records if group_of(r) == suite]
        planners = sorted({r["planner"] for r in rs})
        bins = obstacle_bins(rs)
        binned = len(bins) > 1 and len(bins) <= 4
        styles = ["-", "--", ":", "-."]
        for pi, planner in enumerate(planners):
            for bi, b in enumerate(bins if binned else ["all"]):
                sel = [r for r in rs if r["planner"] == planner and (b == "all" or r.get("obstacles", 0) == b)]
                if not sel:
                    continue
                t = sorted(r["planning_time_ns"] / 1e6 for r in sel if ok(r))
                if not t:
                    continue
                y = [(i + 1) / len(sel) for i in range(len(t))]
                label = planner if b == "all" else f"{planner}, {'unknown' if b is None else b} obstacles"
                ax.step(t, y, where="post", color=f"C{pi}", linestyle=styles[bi % len(styles)], label=label)
        ax.set_xscale("log")
        ax.set_ylim(0, 1.02)
        ax.set_xlabel("planning time (ms, log)")
        ax.set_ylabel("fraction solved")
        ax.set_title(suite)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(out_dir, f"cdf.{ext}"), dpi=130)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("dir")
    ap.add_argument("--reference", default="vcmp", help="planner the speed-ups are relative to")
    ap.add_argument("--no-plot", action="store_true")
    args = ap.parse_args()
    path = os.path.join(args.dir, "results.jsonl")
    if not os.path.exists(path):
        sys.exit(f"{path}: no such file")
    records = load(path)
    if not records:
        sys.exit(f"{path}: no records")
    for n, r in enumerate(records, 1):
        for key in ("planner", "index", "solved", "valid", "planning_time_ns"):
            if key not in r:
                sys.exit(f"{path}: record {n} has no '{key}'")
    meta = {}
    meta_path = os.path.join(args.dir, "meta.json")
    if os.path.exists(meta_path):
        with open(meta_path) as f:
            meta = json.load(f)
    summary = summarize(records, args.reference)
    summary["meta"] = meta
    with open(os.path.join(args.dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    with open(os.path.join(args.dir, "report.md"), "w") as f:
        f.write(report_md(summary, meta))
    if not args.no_plot:
        plot(records, args.dir)


if __name__ == "__main__":
    main()
