"""A 1-s-per-trial evaluator (the batch wall-time measurement, BENCHMARKS.md): Branin after a
one-second sleep, in the JSON-lines protocol of docs/evaluator-protocol.md."""
import json
import math
import sys
import time

for line in sys.stdin:
    p = json.loads(line)["params"]
    x1, x2 = p["x1"], p["x2"]
    y = (x2 - 5.1 / (4 * math.pi**2) * x1**2 + 5 / math.pi * x1 - 6) ** 2
    y += 10 * (1 - 1 / (8 * math.pi)) * math.cos(x1) + 10
    time.sleep(1.0)
    print(json.dumps({"metrics": {"y": y}}), flush=True)
