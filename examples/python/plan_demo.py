"""Plans the shipped Panda demo problem (hand level on a plane through 40 boxes) from Python,
re-checks the path independently and prints the figures. Run with the module on the path:

    PYTHONPATH=build/python python3 examples/python/plan_demo.py [seed]
"""
import os
import sys

import numpy as np
import vcmp

seed = int(sys.argv[1]) if len(sys.argv) > 1 else 1
problem = vcmp.load_problem(os.path.join(vcmp.example_directory(), "panda_plane_demo.json"))
print(f"{problem.source}: {problem.dof} joints, {problem.obstacles} obstacles, {vcmp.lanes} lanes")

result = problem.plan(seed=seed)
if not result.solved:
    sys.exit(f"not solved: {result.reason}")
path = result.simplified
check = problem.check_path(path)
print(f"planning time {result.planning_time_ns / 1e6:.3f} ms, {result.iterations} iterations, {result.nodes} nodes")
print(f"path: {len(path)} waypoints, cost {result.simplified_cost:.3f} (raw {result.cost:.3f})")
print(f"independent check: {'valid' if check['ok'] else check['message']}, worst residual {check['worst_residual']:.2e}")

# The same kernels, batched: which of 1000 random configurations are collision-free, and
# projecting them onto the plane constraint.
rng = np.random.default_rng(seed)
q = rng.uniform(problem.robot.lower, problem.robot.upper, size=(1000, problem.dof))
projected, converged = problem.project(q)
free = problem.valid(projected) & converged
print(f"random configurations: {converged.sum()} of 1000 projected onto the plane, {free.sum()} of those collision-free")
sys.exit(0 if check["ok"] else 1)
