#!/usr/bin/env python3
"""Floods TASK_REQUEST with valid, signed go-home requests (a second implementation of the
messages: the classes PyPI's `lcm-gen -p` writes, signed by lcm_auth), then prints one line:
`result: {"sent": N, "seconds": S}`.

usage: flood_tasks.py --types DIR --lcm-url URL --key FILE --count N --rate PER_SECOND --first-id ID
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import lcm  # noqa: E402
import lcm_auth  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--types", required=True)
ap.add_argument("--lcm-url", required=True)
ap.add_argument("--key", required=True)
ap.add_argument("--count", type=int, required=True)
ap.add_argument("--rate", type=float, required=True)
ap.add_argument("--first-id", type=int, default=1)
args = ap.parse_args()
sys.path.insert(0, args.types)
from grasp import task_request_t  # noqa: E402

key = lcm_auth.read_key(args.key)
lc = lcm.LCM(args.lcm_url)
start = time.time()
for k in range(args.count):
    t = task_request_t()
    t.utime = lcm_auth.now_utime()
    t.task_id = args.first_id + k
    t.task = task_request_t.TASK_GO_HOME
    lc.publish("TASK_REQUEST", lcm_auth.sign(t, "TASK_REQUEST", key, "flood"))
    ahead = start + (k + 1) / args.rate - time.time()
    if ahead > 0:
        time.sleep(ahead)
print("result: " + json.dumps({"sent": args.count, "seconds": time.time() - start}))
