"""A well-behaved flik evaluator: speed peaks at freq = 2 and falls with slope."""
import json
import sys

for line in sys.stdin:
    request = json.loads(line)
    p, c = request["params"], request["context"]
    freq = p.get("x1", 0.0)
    slope = c.get("slope", 0.0)
    speed = 10.0 - (freq - 2.0) ** 2 - 0.1 * slope
    print(json.dumps({"metrics": {"speed": speed, "y": -speed}}), flush=True)
