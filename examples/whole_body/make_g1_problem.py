#!/usr/bin/env python3
"""Writes g1_squat_to_shelf.json: Unitree G1 (29 joints + floating base) reaching from a deep squat with
the waist turned (hands above the side block) to a standing pose with the hands between the middle and
top shelf boards, holding one object with both hands. Facts from ../shared/benchmarks/mcvamp/
whole_body_tasks.json (tasks.g1: stance_cpp, seeds com_planning_start/goal) and embedded_scenes.json
(the humanoid shelf before the Digit shift); the robot files stay in ../shared.

Our choices (docs/whole_body.md): the URDF has its floating joint commented out, so the problem file
adds one at the pelvis ("floating_base": "pelvis"); the feet frames are ankle_roll_link with a 0.10 m
forward offset (the task data's foot frame is unnamed and ~0.1 m ahead of the ankle); the URDF has no
collision spheres besides tiny foot points, so the held object (spheres between the hands) and one sphere
per hand are our own attachments, checked against the shelf. Start and goal are the task's seeds; the
problem loader projects them onto the stack (feet, CoM polygon, hands)."""
import json
import os
from pathlib import Path

SHARED = Path(os.environ.get("VCMP_SHARED_DIR", Path(__file__).resolve().parents[3] / "shared"))
g1 = json.loads((SHARED / "benchmarks/mcvamp/whole_body_tasks.json").read_text())["tasks"]["g1"]
scene = json.loads((SHARED / "benchmarks/mcvamp/embedded_scenes.json").read_text())["scenes"]["digit_shelf"]
here = Path(__file__).resolve().parent
FOOT_OFFSET = 0.10


def pose(wxyz_xyz):
    q = wxyz_xyz[0:4]
    n = sum(x * x for x in q) ** 0.5
    return {"position": wxyz_xyz[4:7], "orientation_wxyz": [x / n for x in q]}


def main(out=here):
    st = g1["stance_cpp"]
    ft = st["feet_tsr"]
    feet = []
    for i, side in ((2, "left"), (3, "right")):
        feet.append({"type": "task_space", "name": f"{side}_foot_on_ground", "frame": f"{side}_ankle_roll_link",
                     "offset": {"position": [FOOT_OFFSET, 0, 0], "orientation_wxyz": [1, 0, 0, 0]},
                     "reference": pose(ft["wTr_per_end_effector"][i]), "lower": ft["lower_per_end_effector"][i],
                     "upper": ft["upper_per_end_effector"][i]})
    com = {"type": "com_polygon", "name": "com_over_support", "polygon": st["com_polygon_ccw_xy"]}
    h = st["hands"]
    hold = {"type": "relative_pose", "name": "hands_hold_object", "frame": "right_rubber_hand",
            "relative_to": "left_rubber_hand", "target": pose(h["T_wxyz_xyz"]), "lower": h["lower"], "upper": h["upper"]}
    names = ["bottom_board", "middle_board", "top_board", "back_wall", "side_block"]
    env = {"cuboids": [{"name": n, "center": c[0:3], "half_extents": [x / 2 for x in c[3:6]]}
                       for n, c in zip(names, scene["cuboids_before_shift_center_full_extents"])]}
    hands = ["left_rubber_hand", "right_rubber_hand", "left_wrist_yaw_link", "right_wrist_yaw_link"]
    attachments = [
        {"name": "object", "link": "left_rubber_hand",
         "spheres": [{"center": [0, -0.06 * k, 0], "radius": 0.03} for k in range(1, 5)], "touch_links": hands},
        {"name": "left_hand_ball", "link": "left_rubber_hand", "spheres": [{"center": [0, 0, 0], "radius": 0.035}],
         "touch_links": hands + ["object"]},
        {"name": "right_hand_ball", "link": "right_rubber_hand", "spheres": [{"center": [0, 0, 0], "radius": 0.035}],
         "touch_links": hands + ["object"]},
    ]
    seeds = g1["seeds"]["configurations"]
    p = {
        "description": "Unitree G1 (floating base + 29 joints): both feet fixed on the ground, CoM over the support "
                       "polygon, both hands holding an object (relative pose); deep squat with the waist turned to a "
                       "standing reach between the middle and top shelf boards (humanoid shelf scene)",
        "robot": {"urdf": "${VCMP_SHARED_DIR}/robots/g1/g1_29dof.urdf", "srdf": "${VCMP_SHARED_DIR}/robots/g1/g1_29dof.srdf",
                  "floating_base": "pelvis"},
        "joint_limits": {"floating_base_x": [-0.3, 0.3], "floating_base_y": [-0.3, 0.3], "floating_base_z": [0.3, 0.9],
                         "floating_base_roll": [-0.5, 0.5], "floating_base_pitch": [-0.5, 0.5],
                         "floating_base_yaw": [-0.5, 0.5]},
        "start": seeds["com_planning_start"]["values"],
        "goal": seeds["com_planning_goal"]["values"],
        "environment": env,
        "attachments": attachments,
        "constraints": feet + [com, hold],
        "planner": {"range": 1.0, "resolution": 0.05, "max_iterations": 20000, "time_limit": 20.0},
    }
    (Path(out) / "g1_squat_to_shelf.json").write_text(json.dumps(p, indent=1) + "\n")


if __name__ == "__main__":
    main()
