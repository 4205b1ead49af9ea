"""A flik evaluator whose reply to trial 1 is one 64 MiB line (written in 1 MiB pieces, so
this script never holds it); every other trial answers properly. With the argument `stall`
the reply to trial 1 is 2 MiB with no end: the script then sleeps instead of finishing it."""
import json
import sys
import time

stall = sys.argv[1:] == ["stall"]
for line in sys.stdin:
    request = json.loads(line)
    x = request["params"]["x1"]
    if request["trial"] == 1:
        piece = "x" * (1 << 20)
        sys.stdout.write('{"metrics": {"y": 1, "pad": "')
        try:
            for _ in range(2 if stall else 64):
                sys.stdout.write(piece)
            sys.stdout.flush()
            if stall:
                time.sleep(600)
            sys.stdout.write('"}}\n')
            sys.stdout.flush()
        except BrokenPipeError:
            sys.exit(0)
    else:
        print(json.dumps({"metrics": {"y": x * x}}), flush=True)
