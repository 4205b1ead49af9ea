"""Scores a run's trials (examples/suite/outside/README.md).

`python3 score.py RUN_DIR MINIMUM`: the median and quartiles over repeats of (best value so
far - MINIMUM) after 20, 30 and 50 trials, for a minimised single objective.

`python3 score.py RUN_DIR R1 R2 TRUE_HV`: for two minimised objectives, the median and
quartiles over repeats of the hypervolume of the first 20, 50 and 100 trials at reference
(R1, R2), and the median as a share of TRUE_HV (the true front's)."""
import json
import os
import statistics
import sys

def hypervolume(points, ref):
    """Area dominated by `points` (both minimised) and bounded by `ref`."""
    inside = sorted(p for p in points if p[0] < ref[0] and p[1] < ref[1])
    area, best_f2 = 0.0, ref[1]
    for k, (f1, f2) in enumerate(inside):
        nxt = inside[k + 1][0] if k + 1 < len(inside) else ref[0]
        best_f2 = min(best_f2, f2)
        area += (nxt - f1) * (ref[1] - best_f2)
    return area


def quartiles(v):
    v = sorted(v)
    return statistics.median(v), v[len(v) // 4], v[(3 * len(v)) // 4]


def successes(run, take):
    """Per repeat, (trial, take(objectives)) of every successful trial in RUN/trials.jsonl."""
    runs = {}
    with open(os.path.join(run, "trials.jsonl")) as log:
        for line in log:
            r = json.loads(line)
            if r.get("status") == "ok":
                runs.setdefault(r["repeat"], []).append((r["trial"], take(r["objectives"])))
    return runs


if len(sys.argv) == 5:
    run, ref, truth = sys.argv[1], (float(sys.argv[2]), float(sys.argv[3])), float(sys.argv[4])
    runs = successes(run, lambda o: o[:2])
    for n in (20, 50, 100):
        m, q1, q3 = quartiles(hypervolume([p for t, p in trials if t < n], ref)
                              for trials in runs.values())
        print(f"n = {n}: HV median {m:.4f} [{q1:.4f}, {q3:.4f}] ({100 * m / truth:.2f} % of the"
              f" true front) over {len(runs)} repeats")
    sys.exit(0)

run, minimum = sys.argv[1], float(sys.argv[2])
runs = successes(run, lambda o: o[0])
for n in (20, 30, 50):
    m, q1, q3 = quartiles(min(y for t, y in trials if t < n) - minimum for trials in runs.values())
    print(f"n = {n}: median {m:.3e} [{q1:.2e}, {q3:.2e}] over {len(runs)} repeats")
