#!/usr/bin/env python3
"""Fits our own collision spheres to a reference shape given as a union of spheres.

Procedure (documented in robots/README.md), per link:
  1. The reference shape is the union of the reference URDF's spheres on that link (e.g. the
     public spherized Panda).
  2. Sample points uniformly inside it (rejection sampling in its bounding box): `targets`.
  3. Candidate spheres: centred at the reference centres, at points 1/4, 1/2, 3/4 along the
     segments between them and at random points inside the shape; each with the largest radius
     (bisection) whose surface, probed in 96 directions, stays within TOL of the shape.
  4. Greedy set cover: repeatedly take the candidate covering most still-uncovered targets,
     until COVER (99.5%) of them are covered.
  5. Prune pass: a chosen sphere is dropped (smallest first) if COVER still holds without it.
  6. Centres are rounded to 1 mm, radii rounded up to 1 mm plus 1 mm (for the centre rounding).
Prints the <collision> elements to paste into our URDF, with the fit statistics.

Usage: fit_spheres.py REFERENCE.urdf TOL_MM LINK [LINK ...]
Pure Python (no numpy) so it runs on a bare machine.
"""
import math
import random
import sys
import xml.etree.ElementTree as ET

COVER = 0.995


def reference_spheres(path):
    root = ET.parse(path).getroot()
    out = {}
    for link in root.findall("link"):
        spheres = []
        for col in link.findall("collision"):
            s = col.find("geometry/sphere")
            if s is None:
                continue
            o = col.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            spheres.append((xyz, float(s.get("radius"))))
        out[link.get("name")] = spheres
    return out


def dist(a, b):
    return math.sqrt(sum((a[i] - b[i]) ** 2 for i in range(3)))


def inside(p, spheres):
    return any(dist(p, c) <= r for c, r in spheres)


def sample_union(spheres, n, rng):
    lo = [min(c[i] - r for c, r in spheres) for i in range(3)]
    hi = [max(c[i] + r for c, r in spheres) for i in range(3)]
    pts = []
    while len(pts) < n:
        p = [rng.uniform(lo[i], hi[i]) for i in range(3)]
        if inside(p, spheres):
            pts.append(p)
    return pts


def directions(n, rng):
    out = []
    for _ in range(n):
        v = [rng.gauss(0, 1) for _ in range(3)]
        s = math.sqrt(sum(x * x for x in v))
        out.append([x / s for x in v])
    return out


def largest_radius(p, spheres, tol, dirs):
    def fits(rho):
        return all(min(dist([p[i] + rho * d[i] for i in range(3)], c) - r for c, r in spheres) <= tol for d in dirs)

    lo, hi = 0.0, 0.3
    for _ in range(14):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def fit(spheres, tol, rng, n_targets=1500, n_random=200):
    targets = sample_union(spheres, n_targets, rng)
    dirs = directions(96, rng)
    centres = [c for c, _ in spheres]
    for a in range(len(spheres)):
        for b in range(a + 1, len(spheres)):
            for t in (0.25, 0.5, 0.75):
                p = [centres[a][i] + t * (centres[b][i] - centres[a][i]) for i in range(3)]
                if inside(p, spheres):
                    centres.append(p)
    centres += sample_union(spheres, n_random, rng)
    candidates = []
    for p in centres:
        rho = largest_radius(p, spheres, tol, dirs)
        mask = 0
        for i, t in enumerate(targets):
            if dist(p, t) <= rho:
                mask |= 1 << i
        candidates.append((p, rho, mask))
    uncovered = (1 << n_targets) - 1
    chosen = []
    while bin(uncovered).count("1") > (1 - COVER) * n_targets:
        p, rho, mask = max(candidates, key=lambda c: bin(c[2] & uncovered).count("1"))
        chosen.append(([round(v, 3) for v in p], math.ceil(rho * 1000) / 1000 + 0.001))
        uncovered &= ~mask
    def covered_count(spheres_):
        return sum(inside(t, spheres_) for t in targets)

    need = COVER * n_targets
    for s in sorted(chosen, key=lambda c: c[1]):
        trial = [c for c in chosen if c is not s]
        if covered_count(trial) >= need:
            chosen = trial
    test = sample_union(spheres, n_targets, rng)
    covered = sum(inside(t, chosen) for t in test) / len(test)
    return chosen, covered


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    ref = reference_spheres(sys.argv[1])
    tol = float(sys.argv[2]) / 1000
    total = 0
    for link in sys.argv[3:]:
        rng = random.Random(20261213)
        ours, covered = fit(ref[link], tol, rng)
        total += len(ours)
        print(f"    <!-- {len(ours)} spheres (reference: {len(ref[link])}); cover {covered * 100:.1f}% of the reference -->")
        for c, r in ours:
            print(f'    <collision><origin xyz="{c[0]:g} {c[1]:g} {c[2]:g}"/><geometry><sphere radius="{r:g}"/></geometry></collision>')
        print(f"  ^ {link}")
    print(f"total {total} spheres")


if __name__ == "__main__":
    main()
