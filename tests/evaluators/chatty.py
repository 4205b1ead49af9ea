"""A flik evaluator that says more than it is asked, chosen by its argument:
`twice` answers each request and then again with a wrong value, both echoing the trial
(the second must not become the next trial's answer); `noread` prints answers without
reading any request (flik must not wait for ever to write one)."""
import json
import sys
import time

mode = sys.argv[1]
if mode == "noread":
    while True:
        print(json.dumps({"metrics": {"y": 1.0}}), flush=True)
        time.sleep(0.001)
for line in sys.stdin:
    request = json.loads(line)
    trial = request["trial"]
    x = request["params"]["x1"]
    print(json.dumps({"trial": trial, "metrics": {"y": x * x}}), flush=True)
    print(json.dumps({"trial": trial, "metrics": {"y": -1000.0}}), flush=True)
