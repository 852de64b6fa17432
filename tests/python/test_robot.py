import os
import unittest

import numpy as np
import vcmp

SHARED = os.environ.get("VCMP_SHARED_DIR", os.path.join(os.path.dirname(__file__), "../../../shared"))


class RobotTest(unittest.TestCase):
    def test_public_panda_flange_at_zero(self):
        m = vcmp.load_robot(os.path.join(SHARED, "robots/panda/panda_spherized.urdf"))
        self.assertEqual(m.dof, 7)
        pose = m.frame_poses(np.zeros((1, 7)), "panda_link8")
        np.testing.assert_allclose(pose[0, :3], [0.088, 0.0, 0.926], atol=1e-9)

    def test_batch_matches_rows(self):
        m = vcmp.load_robot(os.path.join(SHARED, "robots/panda/panda_spherized.urdf"))
        rng = np.random.default_rng(3)
        q = rng.uniform(m.lower, m.upper, size=(5, 7))
        batch = m.frame_poses(q, "panda_grasptarget")
        for i in range(5):
            np.testing.assert_allclose(batch[i], m.frame_poses(q[i], "panda_grasptarget")[0])

    def test_bad_input(self):
        m = vcmp.load_robot(os.path.join(SHARED, "robots/panda/panda_spherized.urdf"))
        with self.assertRaisesRegex(vcmp.Error, "shape"):
            m.frame_poses(np.zeros((2, 6)), "panda_link8")
        with self.assertRaisesRegex(vcmp.Error, "no frame named 'nope'"):
            m.frame_poses(np.zeros((1, 7)), "nope")
        with self.assertRaisesRegex(vcmp.Error, r"q\[0\]\[3\]"):
            q = np.zeros((1, 7))
            q[0, 3] = np.nan
            m.frame_poses(q, "panda_link8")
        with self.assertRaisesRegex(vcmp.Error, "unknown robot"):
            vcmp.load_robot("no_such_robot")


if __name__ == "__main__":
    unittest.main()
