"""smooth.py, but each trial takes 40 ms: slow enough to be killed in the middle of a run."""
import json
import sys
import time

for line in sys.stdin:
    request = json.loads(line)
    p, c = request["params"], request["context"]
    speed = 10.0 - (p.get("x1", 0.0) - 2.0) ** 2 - 0.1 * c.get("slope", 0.0)
    time.sleep(0.04)
    print(json.dumps({"metrics": {"speed": speed, "y": -speed}}), flush=True)
