"""A stand-in for a real robot rig over flik's external evaluator protocol (docs/evaluator-protocol.md).

Longer, higher strides are faster but cost more energy; the rig is a little noisy, seeded
by the trial number so reruns answer the same. Answers {"metrics": {"speed", "energy"}}."""
import json
import random
import sys

for line in sys.stdin:
    request = json.loads(line)
    p = request["params"]
    stride, lift = p["stride"], p["lift"]
    noise = random.Random(request["trial"]).gauss(0.0, 0.01)
    speed = stride * (1.0 - (lift - 0.35) ** 2) + noise
    energy = stride ** 2 + 2.0 * lift ** 2 + 0.1
    print(json.dumps({"metrics": {"speed": speed, "energy": energy}}), flush=True)
