"""A flik evaluator whose reply to trial 1 is one 64 MiB line (written in 1 MiB pieces, so
this script never holds it); every other trial answers properly."""
import json
import sys

for line in sys.stdin:
    request = json.loads(line)
    x = request["params"]["x1"]
    if request["trial"] == 1:
        piece = "x" * (1 << 20)
        sys.stdout.write('{"metrics": {"y": 1, "pad": "')
        try:
            for _ in range(64):
                sys.stdout.write(piece)
            sys.stdout.write('"}}\n')
            sys.stdout.flush()
        except BrokenPipeError:
            sys.exit(0)
    else:
        print(json.dumps({"metrics": {"y": x * x}}), flush=True)
