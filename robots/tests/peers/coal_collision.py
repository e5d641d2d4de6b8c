#!/usr/bin/env python3
"""Independent collision reference for robots/tests/coal_reference.rs: Coal (the successor of
hpp-fcl, `pip install coal`) on geometry exported by the Rust test.

Input (JSON file, argv[1]):
  {"shapes": [[geom, ...], ...],          # per object (a robot link or a scene body), its
                                           # primitives in the object's own frame
   "cases":  [{"poses": {"ID": pose, ...}, # world pose of each object used by the case
               "queries": [[i, j], ...]}]} # object pairs to judge
  geom = {"type": "box", "half_extents": [x, y, z]} | {"type": "cylinder" | "capsule",
          "radius": r, "length": l} (along the geometry frame's z, URDF's convention) |
          {"type": "sphere", "radius": r}; plus "origin": pose (geometry frame in the object frame)
  pose = [tx, ty, tz, r00, r01, r02, r10, r11, r12, r20, r21, r22] (rotation row-major)
Optional "far": a query whose primitives' bounding spheres are all farther apart than this
(m) is answered [null, false] without calling Coal (only the audit uses it).

Output (stdout, JSON): {"coal": version, "results": [[[d, collide, [d_ij, ...]], ...] per query]
per case]} where d_ij is the signed distance of primitive i of the first object and primitive j
of the second (row-major; negative = penetration depth, Coal's GJK/EPA; null when skipped as
"far"), d their minimum (null if all were skipped), and collide Coal's collide() verdict (some
primitive pair in contact).
"""
import json
import sys

import coal
import numpy as np


def pose_matrix(p):
    m = np.eye(4)
    m[:3, 3] = p[:3]
    m[:3, :3] = np.array(p[3:12]).reshape(3, 3)
    return m


def make_geometry(g):
    t = g["type"]
    if t == "box":
        h = g["half_extents"]
        return coal.Box(2 * h[0], 2 * h[1], 2 * h[2]), float(np.linalg.norm(h))
    if t == "cylinder":
        r, l = g["radius"], g["length"]
        return coal.Cylinder(r, l), float(np.hypot(r, l / 2))
    if t == "capsule":
        r, l = g["radius"], g["length"]
        return coal.Capsule(r, l), r + l / 2
    if t == "sphere":
        return coal.Sphere(g["radius"]), g["radius"]
    raise ValueError(f"unknown geometry type {t}")


def main():
    data = json.load(open(sys.argv[1]))
    far = data.get("far")
    shapes = []
    for geoms in data["shapes"]:
        shapes.append(
            [(make_geometry(g), pose_matrix(g["origin"])) for g in geoms]
        )
    dreq = coal.DistanceRequest()
    creq = coal.CollisionRequest()
    out = []
    for case in data["cases"]:
        placed = {}
        for key, p in case["poses"].items():
            m = pose_matrix(p)
            lst = []
            for (geom, radius), origin in shapes[int(key)]:
                w = m @ origin
                lst.append((geom, coal.Transform3s(w[:3, :3], w[:3, 3]), w[:3, 3], radius))
            placed[int(key)] = lst
        res = []
        for i, j in case["queries"]:
            best = None
            hit = False
            prims = []
            for g1, t1, c1, r1 in placed[i]:
                for g2, t2, c2, r2 in placed[j]:
                    if far is not None and np.linalg.norm(c1 - c2) - r1 - r2 > far:
                        prims.append(None)
                        continue
                    dres = coal.DistanceResult()
                    d = coal.distance(g1, t1, g2, t2, dreq, dres)
                    cres = coal.CollisionResult()
                    hit = hit or coal.collide(g1, t1, g2, t2, creq, cres) > 0
                    prims.append(d)
                    best = d if best is None else min(best, d)
            res.append([best, hit, prims])
        out.append(res)
    json.dump({"coal": coal.__version__, "results": out}, sys.stdout)


if __name__ == "__main__":
    main()
