import os
import subprocess
import sys
import threading
import unittest

import numpy as np
import vcmp

SHARED = os.environ.get("VCMP_SHARED_DIR", os.path.join(os.path.dirname(__file__), "../../../shared"))
EXAMPLES = vcmp.example_directory()


def demo():
    return vcmp.load_problem(os.path.join(EXAMPLES, "panda_plane_demo.json"))


class ProblemTest(unittest.TestCase):
    def test_plan_is_valid_and_deterministic(self):
        p = demo()
        r = p.plan(seed=5)
        self.assertTrue(r.solved, r.reason)
        self.assertEqual(r.status, "solved")
        for path in (r.path, r.simplified):
            self.assertEqual(path.shape[1], 7)
            np.testing.assert_allclose(path[0], p.start, atol=1e-6)
            np.testing.assert_allclose(path[-1], p.goal, atol=1e-6)
            c = p.check_path(path)
            self.assertTrue(c["ok"], c["message"])
            self.assertLessEqual(c["largest_gap"], p.settings["resolution"] * (1 + 1e-6))
            self.assertTrue(p.valid(path).all())
            self.assertLessEqual(p.residual(path).max(), p.settings["projection.check_tolerance"])
        again = p.plan(seed=5)
        np.testing.assert_array_equal(r.path, again.path)
        self.assertEqual(r.iterations, again.iterations)
        self.assertGreater(r.stats["extends"], 0)

    def test_plan_with_other_endpoints_and_settings(self):
        p = demo()
        r = p.plan(seed=2, start=p.goal, goal=p.start, settings=["simplify=false"])
        self.assertTrue(r.solved, r.reason)
        np.testing.assert_allclose(r.path[0], p.goal, atol=1e-6)
        np.testing.assert_array_equal(r.path, r.simplified)  # simplification off for this call only
        self.assertTrue(p.settings["simplify"])
        # An endpoint off the manifold is reported, not planned from.
        off = p.start.copy()
        off[0] += 0.3
        bad = p.plan(start=off)
        self.assertFalse(bad.solved)
        self.assertEqual(bad.status, "start invalid")

    def test_check_path_catches_a_broken_path(self):
        p = demo()
        path = p.plan(seed=1).simplified
        moved = path.copy()
        moved[len(path) // 2, 1] += 0.2  # off the plane, and gaps above the resolution
        c = p.check_path(moved)
        self.assertFalse(c["ok"])
        self.assertIn("waypoint", c["message"])
        c = p.check_path(path[len(path) // 4 :])
        self.assertFalse(c["ok"])
        self.assertIn("begin at the start", c["message"])

    def test_valid_agrees_with_explain(self):
        p = demo()
        rng = np.random.default_rng(7)
        q = rng.uniform(p.robot.lower, p.robot.upper, size=(300, 7))
        v = p.valid(q)
        self.assertEqual(v.shape, (300,))
        self.assertTrue(0 < v.sum() < 300)
        for i in range(300):
            self.assertEqual(bool(v[i]), p.explain(q[i]) is None, f"row {i}: {p.explain(q[i])}")
        outside = p.start.copy()
        outside[3] = p.robot.upper[3] + 0.1
        self.assertFalse(p.valid(outside)[0])
        self.assertIn("limit", p.explain(outside))

    def test_project_onto_the_plane(self):
        p = demo()
        rng = np.random.default_rng(3)
        q = rng.uniform(p.robot.lower, p.robot.upper, size=(50, 7))
        self.assertGreater(p.residual(q).min(), 1e-2)
        projected, converged = p.project(q)
        self.assertEqual(projected.shape, q.shape)
        self.assertGreater(converged.sum(), 25)
        self.assertLessEqual(p.residual(projected[converged]).max(), p.settings["projection.tolerance"] * 1.5)

    def test_bad_input_names_the_field(self):
        p = demo()
        with self.assertRaisesRegex(vcmp.Error, r"shape \(n, 7\)"):
            p.valid(np.zeros((2, 6)))
        q = np.zeros(7)
        q[2] = np.inf
        with self.assertRaisesRegex(vcmp.Error, r"q\[0\]\[2\]"):
            p.project(q)
        with self.assertRaisesRegex(vcmp.Error, "range"):
            p.plan(settings=["range=-1"])
        with self.assertRaisesRegex(vcmp.Error, "no_such_setting"):
            p.plan(settings=["no_such_setting=1"])
        with self.assertRaisesRegex(vcmp.Error, "seed"):
            p.plan(seed=-1)
        with self.assertRaisesRegex(vcmp.Error, "nope.json"):
            vcmp.load_problem("nope.json")
        with self.assertRaisesRegex(vcmp.Error, "robot"):
            vcmp.load_problem_string('{"start": [0, 0, 0, 0, 0, 0, 0]}')

    def test_maze_problem_with_attachment(self):
        p = vcmp.load_problem(os.path.join(EXAMPLES, "panda_maze.json"))
        r = p.plan(seed=1, settings=["time_limit=5"])
        self.assertTrue(r.solved, r.reason)
        self.assertTrue(p.check_path(r.simplified)["ok"])

    def test_threads_plan_one_problem(self):
        p = demo()
        seeds = [11, 12, 13, 14]
        alone = {s: p.plan(seed=s, settings=["simplify=false"]).path for s in seeds}
        together = {}

        def run(s):
            together[s] = p.plan(seed=s, settings=["simplify=false"]).path

        threads = [threading.Thread(target=run, args=(s,)) for s in seeds]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for s in seeds:
            np.testing.assert_array_equal(alone[s], together[s])

    def test_example_script_runs(self):
        script = os.path.join(EXAMPLES, "python", "plan_demo.py")
        out = subprocess.run([sys.executable, script, "4"], capture_output=True, text=True, timeout=300)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertIn("independent check: valid", out.stdout)


if __name__ == "__main__":
    unittest.main()
