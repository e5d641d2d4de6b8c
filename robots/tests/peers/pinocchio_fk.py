#!/usr/bin/env python3
"""Independent forward kinematics with Pinocchio (PyPI `pin`) for the robots crate's tests.

Input (stdin, JSON): {"urdf": PATH, "configs": [{JOINT: VALUE, ...}, ...]} with values for the
actuated joints. Mimic joints are computed here from the URDF's own <mimic> tags (read with
xml.etree), not taken from the caller, and given to Pinocchio as explicit joint values
(Pinocchio loads mimic joints as independent joints).
Output (stdout, JSON): {"poses": [{LINK: [x, y, z, qw, qx, qy, qz], ...}, ...]} in the root frame.

With --bench N: {"ns_per_fk": ..., "ns_per_call_overhead": ...} timing
pinocchio.framesForwardKinematics (all joint and link frames) over N calls on random configs.
"""
import json
import sys
import time
import xml.etree.ElementTree as ET

try:
    import numpy as np
    import pinocchio as pin
except ImportError as e:  # pragma: no cover
    sys.stderr.write("pinocchio_fk.py: missing Python package (%s); install with: pip install pin\n" % e)
    sys.exit(3)


def mimic_table(urdf_path):
    root = ET.parse(urdf_path).getroot()
    table = {}
    for j in root.findall("joint"):
        m = j.find("mimic")
        if m is not None and j.get("type") != "fixed":
            table[j.get("name")] = (m.get("joint"), float(m.get("multiplier", "1")), float(m.get("offset", "0")))
    return table


def full_values(cfg, mimics):
    vals = dict(cfg)
    def value(name, depth=0):
        if name in vals:
            return vals[name]
        if name in mimics and depth < 64:
            src, mult, off = mimics[name]
            return mult * value(src, depth + 1) + off
        return 0.0
    for name in mimics:
        vals[name] = value(name)
    return vals


def main():
    args = sys.argv[1:]
    req = json.load(sys.stdin)
    model = pin.buildModelFromUrdf(req["urdf"])
    data = model.createData()
    mimics = mimic_table(req["urdf"])
    if any(model.joints[i].nq != 1 for i in range(1, model.njoints)):
        sys.stderr.write("pinocchio_fk.py: only 1-DOF joints are supported\n")
        sys.exit(4)

    def q_of(cfg):
        vals = full_values(cfg, mimics)
        q = pin.neutral(model)
        for i in range(1, model.njoints):
            q[model.joints[i].idx_q] = vals.get(model.names[i], 0.0)
        return q

    body_frames = [(f.name, i) for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]
    if args and args[0] == "--bench":
        n = int(args[1])
        qs = [q_of(c) for c in req["configs"]]
        m = len(qs)
        for k in range(min(n, 1000)):
            pin.framesForwardKinematics(model, data, qs[k % m])
        t0 = time.perf_counter_ns()
        for k in range(n):
            pin.framesForwardKinematics(model, data, qs[k % m])
        t1 = time.perf_counter_ns()
        # Python call overhead of a trivial bound function with the same arguments.
        t2 = time.perf_counter_ns()
        for k in range(n):
            pin.neutral(model)
        t3 = time.perf_counter_ns()
        json.dump({"ns_per_fk": (t1 - t0) / n, "ns_per_call_overhead": (t3 - t2) / n,
                   "nq": model.nq, "frames": len(model.frames), "pinocchio": pin.__version__}, sys.stdout)
        return
    out = []
    for cfg in req["configs"]:
        pin.framesForwardKinematics(model, data, q_of(cfg))
        poses = {}
        for name, i in body_frames:
            M = data.oMf[i]
            quat = pin.Quaternion(M.rotation)
            t = M.translation
            poses[name] = [float(t[0]), float(t[1]), float(t[2]), float(quat.w), float(quat.x), float(quat.y), float(quat.z)]
        out.append(poses)
    json.dump({"poses": out, "pinocchio": pin.__version__}, sys.stdout)


if __name__ == "__main__":
    main()
