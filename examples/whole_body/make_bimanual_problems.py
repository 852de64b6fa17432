#!/usr/bin/env python3
"""Writes the three bimanual iiwa 14 shelf problems (top->middle, middle->bottom, bottom->top).

Facts used (see docs/whole_body.md): the seed configurations and the right-in-left flange pose of
../shared/benchmarks/mcvamp/whole_body_tasks.json (tasks.bimanual_iiwa), the four shelf boxes of
../shared/benchmarks/mcvamp/iiwa.txt (centre, full extents; halved here). The box held by the
hands is our own: 7 spheres of radius 0.04 m along the left link 7 z axis between the hands."""
import json
from pathlib import Path

SEEDS = {
    "top": [-0.1994994216078726, 0.9140739951190965, -2.236618320862171, 0.5238879195899456, 0.7998441913611017,
            -1.3575398006936048, -1.0153092816310436, 0.24160750214358093, 0.9022665362154509, 2.2897413507442623,
            0.5286854254175202, -0.8636815969096344, -1.4123134496102092, 1.7961899529805394],
    "middle": [-0.5997312520566763, 1.489780849654964, -1.4739679827359913, 1.2905366081785483, -0.04421061906813227,
               -0.8793712572715165, -1.1603461715511334, 0.6478085507050495, 1.5420182953666222, 1.4012033615433137,
               1.2931428651414443, 0.14691416900781198, -0.9348727702323719, 1.864705746202578],
    "bottom": [-0.6430910102907225, 1.9156121024586796, -1.7968254667817805, 1.2945447141185198, -0.023834531305537934,
               -0.876966810663043, -1.7041643160834519, 0.7137057906077047, 1.9675104645685881, 1.728621289619734,
               1.297295659493332, 0.16350904416645204, -0.9339939993465736, 2.3860537824177745],
}
SHELF = [  # iiwa.txt rows: centre, full extents
    ("lower_board", [0.8, 0.3825, 0.3], [0.4, 1.0, 0.014]),
    ("upper_board", [0.8, 0.3825, 0.57], [0.4, 1.0, 0.014]),
    ("back_wall", [1.0, 0.3825, 0.45], [0.03, 1.0, 0.9]),
    ("floor", [0.4, 0.3825, -0.2], [5, 5, 0.2]),
]
TASKS = [("top", "middle"), ("middle", "bottom"), ("bottom", "top")]


def problem(a, b):
    return {
        "description": f"Bimanual iiwa 14: both hands carry a box from the {a} to the {b} level of the shelf; "
                       "the right link 7 is held at a fixed pose in the left link 7 frame (+-0.001 m/rad)",
        "robot": "bimanual_iiwa14",
        "start": SEEDS[a],
        "goal": SEEDS[b],
        "environment": {"cuboids": [{"name": n, "center": c, "half_extents": [e / 2 for e in x]} for n, c, x in SHELF]},
        "attachments": [{
            "name": "box",
            "link": "iiwa_left_iiwa_link_7",
            "spheres": [{"center": [0, 0, round(0.11 + 0.063 * i, 3)], "radius": 0.04} for i in range(7)],
            "touch_links": ["iiwa_left_iiwa_link_7", "iiwa_left_iiwa_link_6", "iiwa_right_iiwa_link_7",
                            "iiwa_right_iiwa_link_6"],
        }],
        "constraints": [{
            "type": "relative_pose",
            "name": "hands_hold_box",
            "frame": "iiwa_right_iiwa_link_7",
            "relative_to": "iiwa_left_iiwa_link_7",
            "target": {"position": [0, 0, 0.6], "orientation_wxyz": [0, 0.927184, -0.374607, 0]},
            "lower": [-0.001] * 6,
            "upper": [0.001] * 6,
        }],
        # edge_attempts 4: bimanual two-stage CPU time per task -18% (30 seeds x 3 tasks, 3 interleaved runs).
        # range 0.9, perturbation 0.45, candidate_iterations 3 (tools/whole_body_sweep.py, docs/whole_body.md):
        # planning CPU time per task 0.50-0.63x of range 1.0 / 0.3 / 1 (100 seeds), iterations 58-86 -> 18-26.
        "planner": {"range": 0.9, "resolution": 0.05, "max_iterations": 20000, "time_limit": 10.0, "edge_attempts": 4,
                    "perturbation": 0.45, "candidate_iterations": 3},
    }


here = Path(__file__).resolve().parent
for a, b in TASKS:
    (here / f"bimanual_{a}_to_{b}.json").write_text(json.dumps(problem(a, b), indent=1) + "\n")
