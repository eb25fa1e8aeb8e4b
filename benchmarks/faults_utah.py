#!/usr/bin/env python3
"""People walking against an empty-room RSS calibration (Utah office).

rss-utah-office/links.csv: 32 nodes, every directed link, 5 channels, 3
sessions; phase = calibration (empty room) or test (2-4 people walking).
Per channel: `macrocal fit --model rssi` on the calibration rows of all
three sessions, then `macrocal faults --params` (no refit) on the same
calibration rows (their false-alarm fraction in the fit's own data) and on
the test rows; per session the fraction of links flagged. To say why, the
per-link change of the mean RSS from calibration to test, and the median
within-link standard deviation (std_dbm) of both phases, and the RMS
residual of either phase against the calibration (sigma x sqrt(chi2/dof)).

Usage: faults_utah.py MACROCAL [LINKS_CSV] [--alpha A]
"""
import csv
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile

CHANNELS = (11, 15, 18, 22, 26)


def run(*args):
    return subprocess.run(list(args), check=True, capture_output=True,
                          text=True).stdout


def main():
    args = [a for a in sys.argv[1:]]
    alpha = 0.01
    if "--alpha" in args:
        k = args.index("--alpha")
        alpha = float(args[k + 1])
        del args[k:k + 2]
    macrocal = args[0]
    path = (args[1] if len(args) > 1 else
            "../shared/data/rss-utah-office/links.csv")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        rows = list(reader)
    col = {name: k for k, name in enumerate(header)}
    sessions = sorted({r[col["session"]] for r in rows})
    model = ["--model", "rssi", "--option", "tx_power=4.5"]
    print(f"alpha {alpha}; fraction of links flagged (|w| above the Sidak "
          "threshold) against the calibration phase's fit, per channel and "
          "session")
    print("channel  sigma (dB)  |w| >  global p (cal / test)  RMS residual "
          "(dB) cal / test  session        calibration  test    test-cal "
          "mean RSS: sd (dB), |d| > 3 dB   std_dbm median cal / test")
    with tempfile.TemporaryDirectory() as tmp:
        for ch in CHANNELS:
            sel = {ph: [r for r in rows if r[col["phase"]] == ph
                        and int(r[col["channel"]]) == ch]
                   for ph in ("calibration", "test")}
            files = {}
            for ph, selected in sel.items():
                files[ph] = os.path.join(tmp, f"{ph}-{ch}.csv")
                with open(files[ph], "w", newline="") as f:
                    w = csv.writer(f, lineterminator="\n")
                    w.writerow(header)
                    w.writerows(selected)
            params = os.path.join(tmp, f"cal-{ch}.json")
            run(macrocal, "fit", *model, "--option", f"channel={ch}",
                files["calibration"], "-o", params)
            reports = {ph: json.loads(run(
                macrocal, "faults", "--params", params, "--alpha", str(alpha),
                "--format", "json", files[ph])) for ph in sel}
            flagged = {ph: {o["line"] for o in reports[ph]["flagged_observations"]}
                       for ph in sel}
            key = lambda r: (r[col["session"]], r[col["transmitter"]],
                             r[col["receiver"]])
            cal_rss = {key(r): float(r[col["measured"]])
                       for r in sel["calibration"]}
            g = reports["test"]["global"]
            rms = {ph: reports[ph]["global"]["sigma"] * math.sqrt(
                reports[ph]["global"]["chi2"] / reports[ph]["global"]["dof"])
                for ph in sel}
            for s in sessions:
                frac = {}
                for ph in sel:
                    lines = [k + 2 for k, r in enumerate(sel[ph])
                             if r[col["session"]] == s]
                    frac[ph] = sum(l in flagged[ph] for l in lines) / len(lines)
                diff = [float(r[col["measured"]]) - cal_rss[key(r)]
                        for r in sel["test"]
                        if r[col["session"]] == s and key(r) in cal_rss]
                std = {ph: statistics.median(
                    float(r[col["std_dbm"]]) for r in sel[ph]
                    if r[col["session"]] == s) for ph in sel}
                print(f"{ch:7d}  {g['sigma']:10.3f}  "
                      f"{reports['test']['reading_threshold']:5.2f}  "
                      f"{reports['calibration']['global']['p_value']:9.3g} / "
                      f"{g['p_value']:<9.3g}  {rms['calibration']:8.3f} / "
                      f"{rms['test']:<13.3f}  {s:13}  "
                      f"{frac['calibration']:11.4f}  {frac['test']:6.4f}  "
                      f"{statistics.pstdev(diff):10.2f}, "
                      f"{100 * sum(abs(d) > 3 for d in diff) / len(diff):5.1f} %"
                      f"                 {std['calibration']:.2f} / "
                      f"{std['test']:.2f}")


if __name__ == "__main__":
    main()
