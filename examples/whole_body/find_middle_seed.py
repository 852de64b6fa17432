#!/usr/bin/env python3
"""Random search for Digit's own "middle" seed (see make_humanoid_problems.py): starting from the blend
MIDDLE_BLEND of box_top_shelf_pickup and bottom, perturbs the base z and arm joints until both segments
bottom -> middle and middle -> top load (the projection of the seed onto the whole stack converges and is
collision-free) and plan. Prints the MIDDLE_CHANGE to paste into the generator.
Usage: find_middle_seed.py VCMP_BINARY [TRIALS]"""
import random
import subprocess
import sys
import tempfile

import make_humanoid_problems as gen

vcmp, trials = sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 200
rng = random.Random(1)
ARMS = [2] + list(range(14, 18)) + list(range(26, 30))  # base z, left arm, right arm (our coordinate order)
with tempfile.TemporaryDirectory() as d:
    for t in range(trials):
        gen.MIDDLE_CHANGE = {} if t == 0 else {i: round(rng.uniform(-0.2, 0.2), 4) for i in ARMS}
        gen.digit(d)
        ok = True
        for seg in ("bottom_to_middle", "middle_to_top"):
            r = subprocess.run([vcmp, "plan", f"{d}/digit_{seg}.json"], capture_output=True, text=True)
            if r.returncode != 0:
                ok = False
                print(f"trial {t}: {seg}: {(r.stderr or r.stdout).strip().splitlines()[-1][-160:]}")
                break
        if ok:
            print("MIDDLE_CHANGE =", gen.MIDDLE_CHANGE)
            sys.exit(0)
sys.exit(1)
