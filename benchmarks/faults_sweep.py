#!/usr/bin/env python3
"""Fault detection benchmark: kind x size x count over seeds, on the shipped simulators.

Every network comes from `macrocal simulate LAYOUT ... --fault KIND
--fault-size S --fault-count N` (docs/faults.md, "Fault injection"): sizes
are in standard deviations of the readings' own noise. Then
`macrocal faults --alpha A` runs on it. Networks:

  calamari     the paper's 32-node testbed geometry, eq. (7) plus Gaussian
               noise (5 cm) and inverse-variance weights
               (--noise-free --noise 5 --weights; faults --sigma-from-weights)
  calamari-sim the same testbed with the simulator's full effects (one-sided
               detection lags growing with distance, frequency mismatch and
               orientation, none of which eq. (7) models), no weights
  random200    a 200-device random geometric network, as calamari
  clock        24 clocks, 4 reference broadcasters, 60 broadcasts each
               (50 ns jitter)
  temperature  8 sensors, 200 instants (0.05 degC noise)

A device is found when it is flagged (in any role); any other flagged device
is a false alarm. Readings are found when their line is flagged (the kinds
whose faulty readings can be told apart: nlos, step). Kinds the model's
own parameters absorb (bias, gain; skew for clocks) are run as controls:
they are calibration, not faults, and should be flagged at the false-alarm
rate only. Prints one markdown table, and the false-alarm rates on clean
networks.

Usage: faults_sweep.py MACROCAL [--seeds N] [--alpha A] [--networks a,b]
                               [--sizes 3,5,8] [--counts 1,3] [--jobs J]
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import tempfile

NETWORKS = {
    "calamari": (["calamari", "--noise-free", "--noise", "5", "--weights"],
                 ["--unit", "cm", "--sigma-from-weights"],
                 {"noise": "transmitter", "stuck": "receiver",
                  "nlos": "receiver", "bias": "transmitter",
                  "gain": "receiver"}),
    "calamari-sim": (["calamari"], ["--unit", "cm"],
                     {"noise": "transmitter", "stuck": "receiver",
                      "nlos": "receiver"}),
    "random200": (["random", "--devices", "200", "--noise-free", "--noise",
                   "5", "--weights"],
                  ["--unit", "cm", "--sigma-from-weights"],
                  {"noise": "transmitter", "stuck": "receiver",
                   "nlos": "receiver", "bias": "transmitter",
                   "gain": "receiver"}),
    "clock": (["clock"], ["--model", "clock"],
              {"noise": "clock", "step": "clock", "drift": "clock",
               "nlos": "clock", "bias": "clock"}),
    "temperature": (["temperature"], ["--model", "temperature"],
                    {"noise": "sensor", "stuck": "sensor", "step": "sensor",
                     "drift": "sensor", "nlos": "sensor", "bias": "sensor",
                     "gain": "sensor"}),
}
ABSORBED = {"bias", "gain"}
# The kind `faults` should report for each injected kind.
EXPECTED_KIND = {"noise": "noise", "stuck": "stuck", "step": "step",
                 "drift": "drift", "nlos": "outliers"}
READING_KINDS = {"nlos", "step"}


def run_one(macrocal, network, kind, size, count, seed, alpha):
    sim_args, fault_args, roles = NETWORKS[network]
    with tempfile.TemporaryDirectory() as d:
        csv, truth = os.path.join(d, "s.csv"), os.path.join(d, "t.json")
        cmd = [macrocal, "simulate", *sim_args, "--seed", str(seed),
               "-o", csv, "--truth-params", truth]
        if kind != "clean":
            cmd += ["--fault", kind, "--fault-size", str(size),
                    "--fault-count", str(count), "--fault-role", roles[kind]]
        subprocess.run(cmd, check=True, capture_output=True)
        with open(truth) as f:
            injected = json.load(f).get("injected_faults",
                                        {"devices": [], "lines": []})
        out = subprocess.run(
            [macrocal, "faults", *fault_args, "--alpha", str(alpha),
             "--max-rounds", "200", "--format", "json", csv],
            check=True, capture_output=True, text=True).stdout
    report = json.loads(out)
    flagged = {d["id"] for d in report["flagged_devices"]}
    kinds = {d["id"]: d["kind"] for d in report["flagged_devices"]}
    lines = {o["line"] for o in report["flagged_observations"]}
    right = sum(1 for dev in injected["devices"]
                if kinds.get(dev) == EXPECTED_KIND.get(kind))
    return (set(injected["devices"]), flagged, set(injected["lines"]), lines,
            not report["global"]["passed"], right)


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
    ap.add_argument("--networks", default=",".join(NETWORKS))
    ap.add_argument("--sizes", default="3,5,8")
    ap.add_argument("--counts", default="1,3")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    networks = a.networks.split(",")
    sizes = [float(s) for s in a.sizes.split(",")]
    counts = [int(c) for c in a.counts.split(",")]
    jobs = {}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for net in networks:
            for seed in range(1, a.seeds + 1):
                jobs[(net, "clean", 0, 0, seed)] = pool.submit(
                    run_one, a.macrocal, net, "clean", 0, 0, seed, a.alpha)
            for kind in NETWORKS[net][2]:
                for size in (sizes if kind != "stuck" else sizes[:1]):
                    for count in counts:
                        for seed in range(1, a.seeds + 1):
                            jobs[(net, kind, size, count, seed)] = pool.submit(
                                run_one, a.macrocal, net, kind, size, count,
                                seed, a.alpha)
        results = {k: v.result() for k, v in jobs.items()}

    print("| network | kind | size (σ) | faulty | devices: precision | recall "
          "| F1 | kind right | readings: precision | recall | F1 |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    groups = {}
    for (net, kind, size, count, seed), r in results.items():
        if kind != "clean":
            groups.setdefault((net, kind, size, count), []).append(r)
    for (net, kind, size, count), rs in sorted(
            groups.items(), key=lambda g: (networks.index(g[0][0]),
                                           list(NETWORKS[g[0][0]][2]).index(
                                               g[0][1]), g[0][2], g[0][3])):
        tp = sum(len(inj & fl) for inj, fl, *_ in rs)
        fp = sum(len(fl - inj) for inj, fl, *_ in rs)
        fn = sum(len(inj - fl) for inj, fl, *_ in rs)
        dp, dr, df = prf(tp, fp, fn)
        cells = [net, kind + (" (absorbed)" if kind in ABSORBED else ""),
                 "–" if kind == "stuck" else f"{size:g}", str(count)]
        if kind in ABSORBED:
            flagged = sum(len(fl) for _, fl, *_ in rs)
            cells += [f"{flagged} flagged in {len(rs)} networks", "–", "–",
                      "–"]
        else:
            right = sum(r[5] for r in rs)
            cells += [f"{dp:.3f}", f"{dr:.3f}", f"{df:.3f}",
                      f"{right / tp:.2f}" if tp else "–"]
        if kind in READING_KINDS:
            rtp = sum(len(il & fl) for _, _, il, fl, *_ in rs)
            rfp = sum(len(fl - il) for _, _, il, fl, *_ in rs)
            rfn = sum(len(il - fl) for _, _, il, fl, *_ in rs)
            cells += [f"{x:.3f}" for x in prf(rtp, rfp, rfn)]
        else:
            cells += ["–"] * 3
        print("| " + " | ".join(cells) + " |")
    print()
    for net in networks:
        clean = [r for k, r in results.items() if k[0] == net and k[1] == "clean"]
        alarms = sum(r[4] for r in clean)
        any_device = sum(1 for r in clean if r[1])
        print(f"{net}: on {len(clean)} clean networks the global test alarmed "
              f"on {alarms}, and {any_device} had a device flagged "
              f"(alpha {a.alpha}).")


if __name__ == "__main__":
    main()
