"""Test problems that are not flik built-ins, for checking the optimizers on problems they were
not tuned on (examples/suite/outside/README.md). JSON-lines evaluator protocol
(docs/evaluator-protocol.md): `python3 problems.py NAME`, NAME one of levy, michalewicz,
shekel, camel, h6noisy (one objective, y) or vlmop2, bnh (two objectives, f1 and f2).
Parameters are read in the order x1, x2, ...; h6noisy's noise comes from a fixed seed per
process (one process per repeat)."""
import json, math, sys, random
name = sys.argv[1]
rng = random.Random(12345)
def levy(x):
    w = [1 + (v - 1) / 4 for v in x]
    s = math.sin(math.pi * w[0]) ** 2
    for wi in w[:-1]:
        s += (wi - 1) ** 2 * (1 + 10 * math.sin(math.pi * wi + 1) ** 2)
    s += (w[-1] - 1) ** 2 * (1 + math.sin(2 * math.pi * w[-1]) ** 2)
    return s
def mich(x):
    return -sum(math.sin(v) * math.sin((i + 1) * v * v / math.pi) ** 20 for i, v in enumerate(x))
SA = [[4]*4,[1]*4,[8]*4,[6]*4,[3,7,3,7],[2,9,2,9],[5,5,3,3],[8,1,8,1],[6,2,6,2],[7,3.6,7,3.6]]
SC = [0.1,0.2,0.2,0.4,0.4,0.6,0.3,0.7,0.5,0.5]
def shekel(x):
    return -sum(1 / (sum((x[j] - SA[i][j]) ** 2 for j in range(4)) + SC[i]) for i in range(10))
def camel(x):
    a, b = x
    return (4 - 2.1 * a * a + a ** 4 / 3) * a * a + a * b + (-4 + 4 * b * b) * b * b
A=[[10,3,17,3.5,1.7,8],[0.05,10,17,0.1,8,14],[3,3.5,1.7,10,17,8],[17,8,0.05,10,0.1,14]]
P=[[.1312,.1696,.5569,.0124,.8283,.5886],[.2329,.4135,.8307,.3736,.1004,.9991],[.2348,.1451,.3522,.2883,.3047,.6650],[.4047,.8828,.8732,.5743,.1091,.0381]]
AL=[1.0,1.2,3.0,3.2]
def h6(x): return -sum(AL[i]*math.exp(-sum(A[i][j]*(x[j]-P[i][j])**2 for j in range(6))) for i in range(4))
def h6noisy(x): return h6(x) + rng.gauss(0, 0.05)
def vlmop2(x):
    # Van Veldhuizen's VLMOP2 (Fonseca-Fleming with n = 2) on [-2, 2]^2: a concave front.
    a = 1 / math.sqrt(2)
    return {"f1": 1 - math.exp(-sum((v - a) ** 2 for v in x)),
            "f2": 1 - math.exp(-sum((v + a) ** 2 for v in x))}
def bnh(x):
    # Binh-Korn without its two constraints, on [0, 5] x [0, 3]: a convex front whose
    # objectives differ in scale by about 3x.
    a, b = x
    return {"f1": 4 * a * a + 4 * b * b, "f2": (a - 5) ** 2 + (b - 5) ** 2}
MULTI = {"vlmop2": vlmop2, "bnh": bnh}
f = {"levy": levy, "michalewicz": mich, "shekel": shekel, "camel": camel, "h6noisy": h6noisy,
     **MULTI}[name]
for line in sys.stdin:
    p = json.loads(line)["params"]
    x = [p[k] for k in sorted(p, key=lambda k: int(k[1:]))]
    print(json.dumps({"metrics": f(x) if name in MULTI else {"y": f(x)}}), flush=True)
