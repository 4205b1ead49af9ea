"""Branin-Hoo over flik's external evaluator protocol (docs/evaluator-protocol.md).

Reads one JSON request per line, {"trial": n, "params": {"x1": .., "x2": ..}, "context": {}},
and answers {"metrics": {"y": ...}} (minimum 0.397887)."""
import json
import math
import sys

for line in sys.stdin:
    p = json.loads(line)["params"]
    x1, x2 = p["x1"], p["x2"]
    b, c, t = 5.1 / (4 * math.pi ** 2), 5 / math.pi, 1 / (8 * math.pi)
    y = (x2 - b * x1 ** 2 + c * x1 - 6) ** 2 + 10 * (1 - t) * math.cos(x1) + 10
    print(json.dumps({"metrics": {"y": y}}), flush=True)
