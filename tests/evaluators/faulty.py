"""A flik evaluator that misbehaves on purpose, chosen by the trial index:
1 crashes, 2 hangs, 3 prints garbage, 4 returns NaN, 5 reports an error, 6 omits the
metric; every other trial answers properly. Stateless, so restarts do not change it."""
import json
import sys
import time

for line in sys.stdin:
    request = json.loads(line)
    trial = request["trial"]
    x = request["params"]["x1"]
    if trial == 1:
        print("motor driver fault", file=sys.stderr, flush=True)
        sys.exit(3)
    elif trial == 2:
        time.sleep(60)
    elif trial == 3:
        print("hello, this is not json", flush=True)
    elif trial == 4:
        print(json.dumps({"metrics": {"y": float("nan")}}), flush=True)
    elif trial == 5:
        print(json.dumps({"error": "robot fell off the table"}), flush=True)
    elif trial == 6:
        print(json.dumps({"metrics": {"z": 1.0}}), flush=True)
    else:
        print(json.dumps({"metrics": {"y": x * x}}), flush=True)
