"""Simple regret of a run's trials: `python3 score.py RUN_DIR MINIMUM` prints the median and
quartiles over repeats of (best value so far - MINIMUM) after 20, 30 and 50 trials, for a
minimised single objective (examples/suite/outside/README.md)."""
import json
import os
import statistics
import sys

run, minimum = sys.argv[1], float(sys.argv[2])
runs = {}
with open(os.path.join(run, "trials.jsonl")) as log:
    for line in log:
        r = json.loads(line)
        if r.get("status") == "ok":
            runs.setdefault(r["repeat"], []).append((r["trial"], r["objectives"][0]))
for n in (20, 30, 50):
    v = sorted(min(y for t, y in trials if t < n) - minimum for trials in runs.values())
    q1, q3 = v[len(v) // 4], v[(3 * len(v)) // 4]
    print(f"n = {n}: median {statistics.median(v):.3e} [{q1:.2e}, {q3:.2e}] over {len(v)} repeats")
