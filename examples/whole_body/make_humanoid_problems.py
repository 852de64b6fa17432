#!/usr/bin/env python3
"""Writes the Digit box-transport problems from the task data in
../shared/benchmarks/mcvamp/whole_body_tasks.json and embedded_scenes.json (facts only; the robot
files stay in ../shared and are named through ${VCMP_SHARED_DIR}).

Digit seeds use the McVAMP layout (base xyz, quaternion xyzw, 24 joints); our floating base is
x, y, z, roll, pitch, yaw with R = Rz Ry Rx, so the quaternion is converted here."""
import json
import math
import os
from pathlib import Path

SHARED = Path(os.environ.get("VCMP_SHARED_DIR", Path(__file__).resolve().parents[3] / "shared"))
tasks = json.loads((SHARED / "benchmarks/mcvamp/whole_body_tasks.json").read_text())["tasks"]
scenes = json.loads((SHARED / "benchmarks/mcvamp/embedded_scenes.json").read_text())["scenes"]
here = Path(__file__).resolve().parent


def unit(q):
    n = math.sqrt(sum(x * x for x in q))
    return [x / n for x in q]


def rpy_from_xyzw(qx, qy, qz, qw):
    qw, qx, qy, qz = unit([qw, qx, qy, qz])
    roll = math.atan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))
    yaw = math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return [roll, pitch, yaw]


def pose(wxyz_xyz):
    return {"position": wxyz_xyz[4:7], "orientation_wxyz": unit(wxyz_xyz[0:4])}


# Our own seeds (see docs/whole_body.md): rack_2 projected with the box hold puts the right elbow 3.3 cm
# into the middle board, so "bottom" is rack_2 with base z and arm joints changed (found by a random
# search for a seed whose projection is collision-free). "middle" (hands between the middle and top
# boards) is not in the task data: it is the joint-space blend MIDDLE_BLEND of box_top_shelf_pickup and
# our bottom (plus MIDDLE_CHANGE, empty: find_middle_seed.py checks that the blend's projection is valid and
# both segments plan, and searches for a change if not). The problem loader projects it.
OWN_SEEDS = {
    "bottom": ("rack_2", {2: -0.0197, 14: 0.1739, 15: 0.008, 16: -0.0917, 17: -0.1311, 26: 0.0038, 27: -0.1227,
                          28: -0.1724, 29: 0.0239}),
}
MIDDLE_BLEND = 0.5  # 0: box_top_shelf_pickup, 1: bottom
MIDDLE_CHANGE = {}


def digit(out=here):
    d = tasks["digit"]
    names = d["configuration_layout"]["names"]
    joint_order = names[7:]

    def config(name):
        if name == "middle":
            a, b = config("box_top_shelf_pickup"), config("bottom")
            q = [x + MIDDLE_BLEND * (y - x) for x, y in zip(a, b)]
            for i, dv in MIDDLE_CHANGE.items():
                q[i] += dv
            return q
        if name in OWN_SEEDS:
            base, change = OWN_SEEDS[name]
            q = config(base)
            for i, dv in change.items():
                q[i] += dv
            return q
        v = d["named_configurations"][name]["values"]
        return v[0:3] + rpy_from_xyzw(*v[3:7]) + v[7:]

    # Our coordinate order: floating base (6), then joints in the URDF's depth-first order, which is
    # the McVAMP group order (left leg, left arm, right leg, right arm).
    ft = d["feet_tsr"]
    feet = []
    for i, side in ((2, "left"), (3, "right")):
        feet.append({"type": "task_space", "name": f"{side}_foot_on_ground", "frame": f"{side}_toe_roll",
                     "reference": pose(ft["wTr_per_end_effector"][i]), "lower": ft["lower_per_end_effector"][i],
                     "upper": ft["upper_per_end_effector"][i]})
    com = {"type": "com_polygon", "name": "com_over_support", "polygon": d["com_constraint"]["polygon_ccw_xy"]}
    loops = [{"type": "distance", "name": l["name"], "frame_a": l["start_frame"], "frame_b": l["end_frame"],
              "length": l["length"]} for l in d["closed_loops"]["loops"]]
    bh = d["box_hold"]
    hold = {"type": "relative_pose", "name": "hands_hold_box", "frame": "right_arm_eef", "relative_to": "left_arm_eef",
            "target": pose(bh["T_wxyz_xyz"]), "lower": bh["lower"], "upper": bh["upper"]}
    sc = scenes["digit_shelf"]
    env = {"cuboids": [{"name": n, "center": c["center"], "half_extents": c["half_extents"]}
                       for n, c in zip(["bottom_board", "middle_board", "top_board", "back_wall", "side_block"],
                                       sc["cuboids"])]}
    box = {"name": "box", "link": "left_arm_eef",
           "spheres": [{"center": c, "radius": 0.02} for c in sc["box_attachment_left_hand"]["sphere_centers"]],
           "touch_links": ["left_elbow", "right_elbow"]}
    limits = {"floating_base_x": [-0.3, 0.3], "floating_base_y": [-0.3, 0.3], "floating_base_z": [-0.7, 0.2],
              "floating_base_roll": [-0.5, 0.5], "floating_base_pitch": [-0.5, 0.5], "floating_base_yaw": [-0.5, 0.5]}
    legs = [("standing", "box_top_shelf_pickup", False, "standing_to_top"),
            ("box_top_shelf_pickup", "bottom", True, "top_to_bottom"),
            ("bottom", "box_top_shelf_pickup", True, "bottom_to_top"),
            ("bottom", "middle", True, "bottom_to_middle"),
            ("middle", "box_top_shelf_pickup", True, "middle_to_top")]
    for a, b, carry, label in legs:
        p = {
            "description": f"Digit ({label.replace('_', ' ')}): both feet fixed on the ground, CoM over the support "
                           "polygon, both Achilles-rod loops closed" + (
                               ", both hands holding the box (relative pose), box attached" if carry else "") +
                           "; shifted humanoid shelf scene",
            "robot": {"urdf": "${VCMP_SHARED_DIR}/robots/digit/digit_model_floating_spherized.urdf",
                      "srdf": "${VCMP_SHARED_DIR}/robots/digit/digit_spherized.srdf"},
            "joint_limits": limits,
            "start": config(a),
            "goal": config(b),
            "environment": env,
            "constraints": feet + [com] + loops + ([hold] if carry else []),
            # range 1.0, perturbation 0.2 (tools/whole_body_sweep.py, docs/whole_body.md): planning CPU time per
            # segment 0.71-0.90x of range 0.75 / 0.3 (100 seeds). candidate_iterations: the default 1
            # (docs/whole_body.md).
            "planner": {"range": 1.0, "resolution": 0.05, "max_iterations": 20000, "time_limit": 20.0,
                        "perturbation": 0.2},
        }
        if carry:
            p["attachments"] = [box]
        (Path(out) / f"digit_{label}.json").write_text(json.dumps(p, indent=1) + "\n")


if __name__ == "__main__":
    digit()
