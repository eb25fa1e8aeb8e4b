#!/usr/bin/env python3
"""Fault detection benchmark: kind x size x count over seeds, on a TOF grid.

Every network is a 5 x 5 grid (10 m spacing), every directed pair ranged
once, measured = (d + e - 0.3) / 0.98 with e ~ N(0, sigma) (the noise of the
calibrated distance), weights 1/sigma^2 (sigma = 5 cm). Faults are injected on `count` devices chosen at random:
  noise  the device's transmissions get `size` x the noise;
  nlos   40 % of the ranges the device receives are longer by size x sigma
         (uniform between size and 2 x size sigma);
and `macrocal faults --sigma-from-weights --alpha A` is run on each. A
device is found when it is flagged in the role faulted; readings (nlos)
are found when their line is flagged. Prints precision, recall and F1 for
devices and readings, and the global false-alarm rate on clean networks.

Usage: faults_sweep.py MACROCAL [--seeds N] [--alpha A]
"""
import argparse
import json
import math
import os
import random
import subprocess
import tempfile

SIGMA = 0.05
SIDE = 5


def network(seed, kind, size, count):
    rng = random.Random(seed)
    n = SIDE * SIDE
    faulty = set(rng.sample(range(n), count)) if kind != "clean" else set()
    rows, bad_lines = [], set()
    line = 1
    for t in range(n):
        for r in range(n):
            if t == r:
                continue
            d = 10 * math.hypot(t % SIDE - r % SIDE, t // SIDE - r // SIDE)
            e = rng.gauss(0, SIGMA)
            if kind == "noise" and t in faulty:
                e *= size
            if kind == "nlos" and r in faulty and rng.random() < 0.4:
                e += SIGMA * size * (1 + rng.random())
                bad_lines.add(line + 1)
            line += 1
            rows.append(f"n{t},n{r},{(d + e - 0.3) / 0.98!r},{d!r},{1 / SIGMA**2!r}")
    text = "transmitter,receiver,measured,truth,weight\n" + "\n".join(rows) + "\n"
    role = "transmitter" if kind == "noise" else "receiver"
    return text, {f"n{d}" for d in faulty}, role, bad_lines


def run(macrocal, text, alpha):
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        f.write(text)
        path = f.name
    try:
        out = subprocess.run(
            [macrocal, "faults", "--sigma-from-weights", "--alpha", str(alpha),
             "--format", "json", path],
            check=True, capture_output=True, text=True).stdout
    finally:
        os.unlink(path)
    return json.loads(out)


def prf(tp, fp, fn):
    p = tp / (tp + fp) if tp + fp else 1.0
    r = tp / (tp + fn) if tp + fn else 1.0
    f = 2 * p * r / (p + r) if p + r else 0.0
    return p, r, f


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("macrocal")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--alpha", type=float, default=0.01)
    a = ap.parse_args()
    alarms = 0
    for s in range(a.seeds):
        j = run(a.macrocal, network(1000 + s, "clean", 0, 0)[0], a.alpha)
        alarms += not j["global"]["passed"]
    print(f"clean networks: global test alarms {alarms} of {a.seeds} "
          f"(alpha {a.alpha})")
    print("kind   size count | devices P     R     F1 | readings P    R     F1")
    for kind, sizes in (("noise", (3, 5, 8)), ("nlos", (5, 10, 20))):
        for size in sizes:
            for count in (1, 3):
                dt = dfp = dfn = rt = rfp = rfn = 0
                for s in range(a.seeds):
                    text, faulty, role, bad = network(s, kind, size, count)
                    j = run(a.macrocal, text, a.alpha)
                    flagged = {d["id"] for d in j["flagged_devices"]
                               if d["role"] == role}
                    dt += len(flagged & faulty)
                    dfp += len({d["id"] for d in j["flagged_devices"]} - faulty)
                    dfn += len(faulty - flagged)
                    if kind == "nlos":
                        lines = {o["line"] for o in j["flagged_observations"]}
                        rt += len(lines & bad)
                        rfp += len(lines - bad)
                        rfn += len(bad - lines)
                dp, dr, df = prf(dt, dfp, dfn)
                reading = ("  -     -     -  " if kind != "nlos" else
                           "%.3f %.3f %.3f" % prf(rt, rfp, rfn))
                print(f"{kind:6} {size:4} {count:5} | {dp:.3f} {dr:.3f} {df:.3f}"
                      f" | {reading}")


if __name__ == "__main__":
    main()
