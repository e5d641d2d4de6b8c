"""The Python side of peers/codec/run: times encode + decode of robot_state_t and
mocap_scene_t with the classes `lcm-gen -p` writes for lcmtypes/lcm/*.lcm, run with PyPI's lcm.

Usage: codec_bench.py TYPES_DIR DATA_DIR REPS TARGET_MS. TYPES_DIR holds the generated
package `grasp`; DATA_DIR the messages our Rust codec encoded (<message>.bin), each decoded
once and checked to encode again to the same bytes, so that every side times the same field
values. Each repetition is a timed loop of encode then decode; prints one JSON object per
message: {"message": "robot_state_t", "bytes": N, "ns": [per rep...]}.
"""

import json
import os
import sys
import time


def bench(cls, name, data_dir, reps, target):
    with open(os.path.join(data_dir, name + ".bin"), "rb") as f:
        data = f.read()
    msg = cls.decode(data)
    if msg.encode() != data:
        sys.exit(f"codec_bench.py: {name} does not encode to the same bytes")
    decode = cls.decode

    def run(iters):
        t0 = time.perf_counter_ns()
        for _ in range(iters):
            decode(msg.encode())
        return time.perf_counter_ns() - t0

    # Calibrate (and warm up): double until a tenth of the target.
    iters = 1
    while True:
        t = run(iters)
        if t >= target / 10:
            break
        iters *= 2
    iters = max(1, int(target / (t / iters)))
    ns = [round(run(iters) / iters, 1) for _ in range(reps)]
    print(json.dumps({"message": name, "bytes": len(data), "ns": ns}), flush=True)


def main():
    if len(sys.argv) != 5:
        sys.exit("usage: codec_bench.py TYPES_DIR DATA_DIR REPS TARGET_MS")
    types_dir, data_dir = sys.argv[1], sys.argv[2]
    reps, target = int(sys.argv[3]), float(sys.argv[4]) * 1e6
    sys.path.insert(0, types_dir)
    from grasp import mocap_scene_t, robot_state_t

    bench(robot_state_t, "robot_state_t", data_dir, reps, target)
    bench(mocap_scene_t, "mocap_scene_t", data_dir, reps, target)


if __name__ == "__main__":
    main()
