#!/usr/bin/python3
"""macrocal against its peers at scale, and how its cost grows.

Generates random geometric networks (about 20 neighbours per device, both
directions observed) and an all-pairs grid with the peers' generator
(../shared/peers/gen.py), runs `macrocal fit --model tof --method joint` on
each under /usr/bin/time -v, and, where asked, the peers on the same files
(../shared/peers: scipy LSQR with column scaling, scipy normal equations with
SuperLU in symmetric mode, Ceres 2.1 Gauss-Newton). Prints a Markdown table:
rows, devices, program, solver, wall time per stage, whole-program wall time,
peak RSS, and the mean relative error after calibration (the paper's metric,
in-sample: mean |d_hat - d*| / d* over all rows), with the difference from
the best peer's. Optionally fits time against observations on a log-log
scale and writes the plot (PNG).

usage:
  benchmarks/scale.py build/release/apps/macrocal [--sizes 1000,10000,100000]
      [--seeds 2002] [--grid] [--peers ceres-gn,scipy-lsqr-scaled]
      [--peers-build /tmp/peers-build] [--data /tmp/macrocal-scale]
      [--reps 1] [--plot docs/images/scaling.png] [--solver auto]
      [--uncertainty off]
  benchmarks/scale.py --replot TABLE.md --plot docs/images/scaling.png

The peers' Ceres program is built with
  cmake -S ../shared/peers/ceres -B /tmp/peers-build -DCMAKE_BUILD_TYPE=Release
  cmake --build /tmp/peers-build -j2
Runs are sequential (never two at once on a 2-core machine). Each CSV is read
once before its runs, so that every program starts from the page cache.
"""
import argparse
import json
import math
import os
import re
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PEERS_DIR = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "peers"))
PY = "/usr/bin/python3"


def peer_command(peer, csv, build):
    scipy = [PY, os.path.join(PEERS_DIR, "solve_scipy.py"), csv]
    return {
        "scipy-lsqr-scaled": scipy + ["--method", "lsqr", "--scale"],
        "scipy-ne-splu-sym": scipy + ["--method", "ne", "--solver", "splu-sym"],
        "ceres-gn": [os.path.join(build, "calib_ceres"), csv, "--gn"],
        "ceres-lm": [os.path.join(build, "calib_ceres"), csv],
    }[peer]


def generate(data, name, args):
    prefix = os.path.join(data, name)
    if not os.path.exists(prefix + ".csv"):
        subprocess.run([PY, os.path.join(PEERS_DIR, "gen.py"), *args,
                        "--out", prefix], check=True, stdout=subprocess.DEVNULL)
    return prefix + ".csv"


def warm(path):
    with open(path, "rb") as f:
        while f.read(1 << 24):
            pass


def timed(cmd, timeout):
    """Runs cmd under /usr/bin/time -v: (stdout, stderr, wall s, peak MiB)."""
    t0 = time.perf_counter()
    p = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True,
                       text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n"
                           f"{p.stderr[-2000:]}")
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    return p.stdout, p.stderr, wall, int(rss.group(1)) / 1024 if rss else math.nan


class Rows:
    """The observations of a CSV as index arrays, for the error metric."""

    def __init__(self, csv):
        import pandas as pd
        df = pd.read_csv(csv, usecols=["transmitter", "receiver", "measured",
                                       "truth"])
        ids = pd.Index(pd.unique(pd.concat([df.transmitter, df.receiver])))
        self.ids = ids
        self.t = ids.get_indexer(df.transmitter)
        self.r = ids.get_indexer(df.receiver)
        self.d = df.measured.to_numpy()
        self.truth = df.truth.to_numpy()

    def error(self, parameters_json):
        """Mean relative error of the calibrated distances (NaN rows: none)."""
        with open(parameters_json) as f:
            p = json.load(f)
        index = {name: i for i, name in enumerate(self.ids)}
        value = {k: np.full(len(self.ids), np.nan)
                 for k in ("tx_bias", "tx_gain", "rx_bias", "rx_gain")}
        for dev in p["devices"]:
            i = index.get(dev["id"])
            if i is None:
                continue
            for k, v in dev["parameters"].items():
                if k in value and v.get("value") is not None:
                    value[k][i] = v["value"]
        pred = (value["tx_bias"][self.t] + value["rx_bias"][self.r] +
                (value["tx_gain"][self.t] + value["rx_gain"][self.r]) * self.d)
        ok = np.isfinite(pred)
        return float(np.mean(np.abs(pred[ok] - self.truth[ok]) /
                             self.truth[ok])), int((~ok).sum())


def run_macrocal(binary, csv, out_json, solver, uncertainty, timeout):
    cmd = [binary, "fit", csv, "--model", "tof", "--unit", "cm", "--method",
           "joint", "--solver", solver, "--uncertainty", uncertainty,
           "--timings", "-o", out_json]
    _, err, wall, rss = timed(cmd, timeout)
    line = re.search(r"timings: read ([\d.e+-]+) s, fit ([\d.e+-]+) s \(solver: "
                     r"assemble/analyse ([\d.e+-]+) s, factor/setup ([\d.e+-]+) s, "
                     r"solve ([\d.e+-]+) s\), report ([\d.e+-]+) s, write "
                     r"([\d.e+-]+) s", err)
    stages = [float(x) for x in line.groups()] if line else [math.nan] * 7
    with open(out_json) as f:
        fit = json.load(f)["fit"]
    return dict(program="macrocal", wall=wall, rss=rss, read=stages[0],
                fit=stages[1], assemble=stages[2], setup=stages[3],
                solve=stages[4], write=stages[5] + stages[6],
                solver=fit.get("backend", ""),
                iterations=fit.get("solver_iterations", 0),
                optimality=fit.get("relative_gradient", 0))


def run_peer(peer, csv, build, timeout):
    out, _, wall, rss = timed(peer_command(peer, csv, build), timeout)
    j = json.loads(out.strip().splitlines()[-1])
    solve = j.get("solve_s", math.nan)
    return dict(program=peer, wall=wall, rss=rss, read=j.get("parse_s"),
                fit=(j.get("assemble_s") or 0) + (solve or 0),
                assemble=j.get("assemble_s"), setup=math.nan, solve=solve,
                write=math.nan, solver="", iterations=j.get("itn", 0),
                err=j.get("err_after"))


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return f"{v:.{digits}g}"


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("macrocal", nargs="?", default="build/release/apps/macrocal")
    ap.add_argument("--sizes", default="1000,10000,100000")
    ap.add_argument("--seeds", default="2002")
    ap.add_argument("--grid", action="store_true",
                    help="also the 40 x 25 all-pairs grid (1000 devices)")
    ap.add_argument("--peers", default="",
                    help="comma-separated: ceres-gn, ceres-lm, "
                         "scipy-lsqr-scaled, scipy-ne-splu-sym")
    ap.add_argument("--peers-build", default="/tmp/peers-build")
    ap.add_argument("--peer-max-devices", type=int, default=100000)
    ap.add_argument("--data", default="/tmp/macrocal-scale")
    ap.add_argument("--solver", default="auto")
    ap.add_argument("--uncertainty", default="off",
                    help="macrocal's --uncertainty (default off: the peers "
                         "compute no standard errors)")
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--timeout", type=int, default=1800)
    ap.add_argument("--plot", default="")
    ap.add_argument("--replot", default="",
                    help="a table this script printed: fit and plot its "
                         "macrocal rows again, running nothing")
    a = ap.parse_args()
    if a.replot:
        report_growth(points_from_table(a.replot), a.plot)
        return 0
    os.makedirs(a.data, exist_ok=True)
    sets = []
    for n in [int(s) for s in a.sizes.split(",") if s]:
        for seed in [int(s) for s in a.seeds.split(",")]:
            sets.append((f"rgg_{n}_s{seed}", n,
                         ["--n", str(n), "--seed", str(seed)]))
    if a.grid:
        sets.append(("grid_1000", 1000, ["--layout", "grid", "--nx", "40",
                                         "--ny", "25", "--spacing", "30"]))
    peers = [p for p in a.peers.split(",") if p]
    print("| network | rows | devices | program | solver | read s | assemble s "
          "| setup/factor s | solve s | write s | wall s | peak RSS MiB | err after "
          "| Δ err vs best peer |")
    print("|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    points = []
    for name, n, gen_args in sets:
        csv = generate(a.data, name, gen_args)
        rows = Rows(csv)
        results = []
        for rep in range(a.reps):
            warm(csv)
            out_json = os.path.join(a.data, name + ".macrocal.json")
            r = run_macrocal(a.macrocal, csv, out_json, a.solver,
                             a.uncertainty, a.timeout)
            r["err"], r["undetermined"] = rows.error(out_json)
            results.append(r)
        best = min(results, key=lambda r: r["wall"])
        peer_results = []
        if n <= a.peer_max_devices:
            for peer in peers:
                warm(csv)
                peer_results.append(run_peer(peer, csv, a.peers_build,
                                             a.timeout))
        peer_err = min((p["err"] for p in peer_results), default=None)
        for r in [best] + peer_results:
            delta = ("–" if peer_err is None or r["err"] is None else
                     f"{100 * (r['err'] - peer_err) / peer_err:+.3f} %")
            solver = r["solver"]
            solver = ("AMG-PCG" if "BoomerAMG" in solver else
                      "Jacobi-CG" if "Jacobi" in solver else
                      "CHOLMOD" if "CHOLMOD" in solver else solver)
            if r["program"] == "macrocal" and r["iterations"]:
                solver += f" ({r['iterations']} it.)"
            print(f"| {name} | {len(rows.d):,} | {len(rows.ids):,} | "
                  f"{r['program']} | {solver} | {fmt(r['read'])} | "
                  f"{fmt(r['assemble'])} | {fmt(r['setup'])} | "
                  f"{fmt(r['solve'])} | {fmt(r['write'])} | {fmt(r['wall'])} | "
                  f"{fmt(r['rss'], 4)} | {100 * r['err']:.4f} % | {delta} |",
                  flush=True)
        if name.startswith("rgg_"):
            points.append((len(rows.d), best["wall"], solver))
    report_growth(points, a.plot)


def points_from_table(path):
    """(rows, wall s, solver) of the macrocal rgg_ rows of a printed table."""
    points = []
    with open(path) as f:
        for line in f:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if (len(cells) >= 11 and cells[0].startswith("rgg_") and
                    cells[3] == "macrocal"):
                points.append((int(cells[1].replace(",", "")),
                               float(cells[10]), cells[4].split(" ")[0]))
    return points


def report_growth(points, plot, past_startup=100000):
    """Fits wall time against rows on log-log axes and plots it.

    The exponent is fitted on the runs of at least `past_startup` rows,
    where the fixed cost of starting the program (about 0.05 s) no longer
    counts; the fit over every run is printed too."""
    if len(points) < 2:
        return
    rows = np.array([p[0] for p in points], dtype=float)
    wall = np.array([p[1] for p in points], dtype=float)
    slope_all, _ = np.polyfit(np.log10(rows), np.log10(wall), 1)
    large = rows >= past_startup
    fit_rows = rows[large] if large.sum() >= 2 else rows
    fit_wall = wall[large] if large.sum() >= 2 else wall
    slope, intercept = np.polyfit(np.log10(fit_rows), np.log10(fit_wall), 1)
    print(f"\nwall time ~ observations^{slope:.2f} from {int(fit_rows.min()):,} "
          f"rows on ({len(fit_rows)} runs); ^{slope_all:.2f} over all "
          f"{len(rows)} runs (least squares on log-log)")
    if not plot:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for solver, marker in (("CHOLMOD", "o"), ("AMG-PCG", "s"),
                           ("Jacobi-CG", "^")):
        pick = [i for i, p in enumerate(points) if p[2].startswith(solver)]
        if pick:
            label = {"CHOLMOD": "direct (CHOLMOD)", "AMG-PCG":
                     "AMG-preconditioned CG (hypre)",
                     "Jacobi-CG": "Jacobi CG"}[solver]
            ax.loglog(rows[pick], wall[pick], marker, label=label)
    xs = np.log10(np.array([fit_rows.min(), fit_rows.max()]))
    ax.loglog(10 ** xs, 10 ** (intercept + slope * xs), "-",
              label=f"fit from {int(fit_rows.min()):,} rows: "
                    f"time ∝ rows^{slope:.2f}")
    ax.set_xlabel("observations (rows)")
    ax.set_ylabel("wall time, s (whole program)")
    ax.set_title("macrocal fit --model tof, random networks, 2 cores")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(plot, dpi=120, metadata={"Software": None})
    print(f"plot: {plot}")

if __name__ == "__main__":
    sys.exit(main())
