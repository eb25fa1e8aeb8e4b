#!/usr/bin/env python3
"""Fault detection against the labelled anomalies of the Suthaharan motes.

Runs `macrocal faults --model temperature` on singlehop.csv and scores, per
site, the instants (events) it flags against the instants with a labelled
reading; then the same for a plain robust 3-sigma rule on the difference of
the co-located pair (1.4826 x MAD about the median).

Usage: faults_suthaharan.py MACROCAL [SINGLEHOP_CSV]
"""
import csv
import json
import statistics
import subprocess
import sys


def main():
    macrocal = sys.argv[1]
    path = (sys.argv[2] if len(sys.argv) > 2 else
            "../shared/data/temperature-suthaharan/singlehop.csv")
    out = subprocess.run([macrocal, "faults", "--model", "temperature",
                          "--max-rounds", "200", "--format", "json", path],
                         check=True, capture_output=True, text=True).stdout
    report = json.loads(out)
    rows = list(csv.DictReader(open(path)))
    line = {i + 2: r for i, r in enumerate(rows)}
    labelled, readings = {}, {}
    for r in rows:
        labelled[r["event"]] = labelled.get(r["event"], False) or r["label"] == "1"
        readings.setdefault(r["event"], []).append(r)
    flagged = {line[o["line"]]["event"] for o in report["flagged_observations"]}
    print(f"{len(report['rounds']) - 1} exclusions; final global test "
          f"{'passes' if report['final']['passed'] else 'fails'}")
    print("site     labelled | faults: flagged precision recall | "
          "3-sigma: flagged precision recall")
    for site in ("indoor", "outdoor"):
        events = [e for e in labelled if e.startswith(site)]
        positives = sum(labelled[e] for e in events)
        ours = [e for e in flagged if e.startswith(site)]
        tp = sum(labelled[e] for e in ours)
        diff = {e: float(readings[e][0]["value"]) - float(readings[e][1]["value"])
                for e in events if len(readings[e]) == 2}
        med = statistics.median(diff.values())
        sd = 1.4826 * statistics.median(abs(v - med) for v in diff.values())
        rule = [e for e, v in diff.items() if abs(v - med) > 3 * sd]
        rtp = sum(labelled[e] for e in rule)
        print(f"{site:8} {positives:8} | {len(ours):7} {tp / max(1, len(ours)):9.2f}"
              f" {tp / positives:6.2f} | {len(rule):7} "
              f"{rtp / max(1, len(rule)):9.2f} {rtp / positives:6.2f}")


if __name__ == "__main__":
    main()
