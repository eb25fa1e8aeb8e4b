#!/usr/bin/env python3
"""Blocked line of sight against a line-of-sight calibration (DW1000).

uwb-dw1000-los-nlos/{los,nlos_metal,nlos_water}.csv: one pair (176 -> 177) at
1.0-9.0 m in 0.5 m steps, 500 ranges per distance. `macrocal fit` on the
clear line-of-sight ranges, then `macrocal faults --params` (no refit) on
the ranges behind the aluminium plate and the water container; per file and
per distance the fraction of ranges flagged and the mean offset of the
ranges from the calibration in units of its noise scale sigma.

The false-alarm fraction on line of sight itself, on ranges the calibration
did not see, two ways: fitted on every other distance (1.0, 2.0, ..., 9.0 m)
and tested on the others; fitted on the first 250 ranges of every distance
(in time order) and tested on the last 250. And per distance how far the
LOS errors are from a normal law.

Usage: faults_uwb_nlos.py MACROCAL [DATA_DIR] [--alpha A]
"""
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile


def run(*args):
    return subprocess.run(list(args), check=True, capture_output=True,
                          text=True).stdout


def write_rows(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


def read(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, list(r)


def test(macrocal, params, path, alpha, tmp):
    """faults --params: the report, and per input line the truth."""
    report = json.loads(run(macrocal, "faults", "--params", params,
                            "--alpha", str(alpha), "--format", "json", path))
    applied = os.path.join(tmp, "applied.csv")
    run(macrocal, "apply", "--params", params, path, "-o", applied)
    header, rows = read(applied)
    t, c = header.index("truth"), header.index("calibrated")
    by_distance = {}
    for k, row in enumerate(rows):
        by_distance.setdefault(float(row[t]), []).append(
            (k + 2, float(row[c]) - float(row[t])))
    return report, by_distance


def table(title, report, by_distance):
    flagged = {o["line"] for o in report["flagged_observations"]}
    sigma = report["global"]["sigma"]
    g = report["global"]
    print(f"== {title}: {report['observations']} ranges, sigma {sigma:.4f} m "
          f"({g['sigma_source']}), |w| > {report['reading_threshold']:.3f}; "
          f"global chi2 {g['chi2']:.1f} on {g['dof']} dof, p = "
          f"{g['p_value']:.3g}; devices flagged: "
          + (", ".join(f"{d['id']} {d['role']} {d['kind']} "
                       f"{d['effect']:+.3f} m"
                       for d in report["flagged_devices"]) or "none"))
    print("truth (m)  flagged  fraction  mean offset (sigma)")
    total = 0
    for d in sorted(by_distance):
        rows = by_distance[d]
        n = sum(line in flagged for line, _ in rows)
        total += n
        offset = statistics.fmean(e for _, e in rows) / sigma
        print(f"{d:9.1f}  {n:7d}  {n / len(rows):8.3f}  {offset:+8.2f}")
    print(f"all        {total:7d}  {total / report['observations']:8.4f}")
    return total


def normality(header, rows):
    """Per distance: SD, skewness, excess kurtosis, share beyond 3 SD."""
    t, m = header.index("truth"), header.index("measured")
    by = {}
    for row in rows:
        by.setdefault(float(row[t]), []).append(float(row[m]))
    print("== LOS ranges per distance (about their own mean): normal law: "
          "skewness 0, excess kurtosis 0, 0.27 % beyond 3 SD")
    print("truth (m)  SD (m)  skewness  excess kurtosis  beyond 3 SD")
    for d in sorted(by):
        v = by[d]
        mu = statistics.fmean(v)
        sd = statistics.pstdev(v)
        skew = statistics.fmean(((x - mu) / sd) ** 3 for x in v)
        kurt = statistics.fmean(((x - mu) / sd) ** 4 for x in v) - 3
        out = sum(abs(x - mu) > 3 * sd for x in v) / len(v)
        print(f"{d:9.1f}  {sd:6.4f}  {skew:+8.2f}  {kurt:+15.2f}  "
              f"{100 * out:9.1f} %")


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--alpha")]
    alpha = 0.01
    for k, a in enumerate(sys.argv):
        if a == "--alpha":
            alpha = float(sys.argv[k + 1])
            args.remove(sys.argv[k + 1])
        elif a.startswith("--alpha="):
            alpha = float(a.split("=", 1)[1])
    macrocal = args[0]
    data = args[1] if len(args) > 1 else "../shared/data/uwb-dw1000-los-nlos"
    header, los = read(os.path.join(data, "los.csv"))
    t = header.index("truth")
    with tempfile.TemporaryDirectory() as tmp:
        params = os.path.join(tmp, "los.json")
        run(macrocal, "fit", os.path.join(data, "los.csv"), "-o", params)
        for name in ("nlos_metal", "nlos_water"):
            report, by = test(macrocal, params,
                              os.path.join(data, name + ".csv"), alpha, tmp)
            table(f"{name} against the LOS fit", report, by)
            print()
        # False alarms on LOS ranges the fit did not see.
        distances = sorted({float(r[t]) for r in los})
        fit_d = set(distances[0::2])
        seen = {}
        first, last = [], []
        for r in los:
            k = seen[r[t]] = seen.get(r[t], 0) + 1
            (first if k <= 250 else last).append(r)
        for title, train, held in (
                ("LOS, fitted on 1.0, 2.0, ..., 9.0 m, tested on 1.5, ..., "
                 "8.5 m", [r for r in los if float(r[t]) in fit_d],
                 [r for r in los if float(r[t]) not in fit_d]),
                ("LOS, fitted on the first 250 ranges of each distance, "
                 "tested on the last 250", first, last)):
            train_path = os.path.join(tmp, "train.csv")
            held_path = os.path.join(tmp, "held.csv")
            write_rows(train_path, header, train)
            write_rows(held_path, header, held)
            p = os.path.join(tmp, "half.json")
            run(macrocal, "fit", train_path, "-o", p)
            report, by = test(macrocal, p, held_path, alpha, tmp)
            table(title, report, by)
            print()
        normality(header, los)


if __name__ == "__main__":
    main()
