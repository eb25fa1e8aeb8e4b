#!/usr/bin/env python3
"""Event-level exclusion on the OpenSky receptions, and the held-out sync error.

1. Runs `macrocal faults --model clock` on receptions.csv (offset-only
   clocks, delay_column=none) and lists the events excluded whole
   (`flagged_events`) and the readings excluded alone.
2. `macrocal compare` (5-fold over events, seed 1, and blocked folds) on the
   whole file and on the file without the excluded events: the held-out
   error of the joint method. (The second file's folds hold out fewer and
   cleaner events, so this mixes a better fit with an easier test.)
3. The like-for-like test: the file's four `set`s are four contiguous
   stretches of time. For each set, faults runs on the other three; joint
   is fitted (`fit`) on the other three with all their events and without
   the events faults excluded there; `apply` calibrates the held-out set,
   and the synchronisation error (difference of the calibrated times of
   every pair of receivers of one event; receivers the training sets never
   heard are left out) is summed over the same held-out events for both
   fits: all of them, and those that faults on the whole
   file does not exclude.

Usage: faults_opensky.py MACROCAL [RECEPTIONS_CSV] [--max-rounds N]
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

CLOCK = ["--model", "clock", "--option", "delay_column=none",
         "--option", "skew=false"]


def run(args):
    return subprocess.run(args, check=True, capture_output=True,
                          text=True).stdout


def write(path, header, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def faults(macrocal, path, max_rounds):
    return json.loads(run([macrocal, "faults", *CLOCK, "--max-rounds",
                           str(max_rounds), "--format", "json", path]))


def joint_heldout(macrocal, path, folds):
    out = json.loads(run([macrocal, "compare", *CLOCK, "--folds", folds,
                          "--format", "json", path]))
    return out["methods"]["joint"]["heldout"]


def summary(errors):
    if not errors:
        return {"pairs": 0, "rmse": math.nan, "mean": math.nan, "p95": math.nan}
    a = sorted(abs(e) for e in errors)
    return {"pairs": len(a),
            "rmse": math.sqrt(sum(e * e for e in a) / len(a)),
            "mean": sum(a) / len(a),
            "p95": a[min(len(a) - 1, int(math.ceil(0.95 * len(a))) - 1)]}


def sync_errors(calibrated_csv, events):
    by_event = {}
    for r in csv.DictReader(open(calibrated_csv)):
        if r["event"] in events and r["calibrated"] != "":
            by_event.setdefault(r["event"], []).append(float(r["calibrated"]))
    errors = []
    for times in by_event.values():
        for i in range(len(times)):
            for j in range(i + 1, len(times)):
                errors.append(times[i] - times[j])
    return errors


def main():
    args = sys.argv[1:]
    max_rounds = 50
    if "--max-rounds" in args:
        k = args.index("--max-rounds")
        max_rounds = int(args[k + 1])
        del args[k:k + 2]
    macrocal = args[0]
    path = (args[1] if len(args) > 1 else
            "../shared/data/clock-opensky-mlat/receptions.csv")
    rows = list(csv.DictReader(open(path)))
    header = list(rows[0].keys())
    line = {i + 2: r for i, r in enumerate(rows)}

    report = faults(macrocal, path, max_rounds)
    bad = [e["event"] for e in report["flagged_events"]]
    alone = [o for o in report["flagged_observations"]
             if line[o["line"]]["event"] not in bad]
    print(f"faults --max-rounds {max_rounds}: {len(report['rounds']) - 1} "
          f"exclusions; global chi2 {report['global']['chi2']:.1f} on "
          f"{report['global']['dof']} -> {report['final']['chi2']:.1f} on "
          f"{report['final']['dof']} ("
          f"{'passes' if report['final']['passed'] else 'fails'})")
    print(f"events excluded whole: {len(bad)}; readings excluded alone: "
          f"{len(alone)}; devices flagged: {len(report['flagged_devices'])}")
    for e in report["flagged_events"]:
        print(f"  {e['event']}: statistic {e['statistic']:.1f} on "
              f"{e['dof']:.2f} dof, p {e['p_value']:.3g}; without its worst "
              f"reading {e['remainder']:.1f}, p {e['remainder_p_value']:.3g}; "
              f"receivers {' '.join(e['devices'])}")

    with tempfile.TemporaryDirectory() as tmp:
        kept = os.path.join(tmp, "kept.csv")
        write(kept, header, [r for r in rows if r["event"] not in bad])
        print("\ncompare, joint, held-out (the second file lacks the "
              "excluded events):")
        print("folds        file                     RMS   mean |e|   p95 |e|")
        for folds in ("5", "blocked"):
            for name, p in (("all events", path), ("without excluded", kept)):
                h = joint_heldout(macrocal, p, folds)
                print(f"{folds:12} {name:18} {h['rmse']:9.1f} "
                      f"{h['mean_abs_error']:10.1f} {h['p95_abs_error']:9.1f}")

        print("\nby set (faults and fit on the other three sets; the same "
              "held-out events for both fits):")
        print("set  excluded | all held-out events: pairs, RMS, mean |e| "
              "(all / without) | held-out events faults keeps: pairs, RMS, "
              "mean |e| (all / without)")
        totals = {k: [] for k in ("all_all", "all_wo", "kept_all", "kept_wo")}
        sets = sorted({r["set"] for r in rows})
        for s in sets:
            train = os.path.join(tmp, f"train{s}.csv")
            test = os.path.join(tmp, f"test{s}.csv")
            train_rows = [r for r in rows if r["set"] != s]
            write(train, header, train_rows)
            # Only receivers the training sets know: apply leaves every
            # reading of the file uncalibrated when one receiver has no
            # centre in the parameter file (noted in docs/faults.md).
            known = {r["receiver"] for r in train_rows}
            write(test, header, [r for r in rows
                                 if r["set"] == s and r["receiver"] in known])
            fold_bad = {e["event"] for e in
                        faults(macrocal, train, max_rounds)["flagged_events"]}
            train_kept = os.path.join(tmp, f"train{s}_kept.csv")
            write(train_kept, header,
                  [r for r in train_rows if r["event"] not in fold_bad])
            test_events = {r["event"] for r in rows if r["set"] == s}
            clean_events = test_events - set(bad)
            errs = {}
            for name, t in (("all", train), ("wo", train_kept)):
                params = os.path.join(tmp, f"params{s}{name}.json")
                out = os.path.join(tmp, f"cal{s}{name}.csv")
                run([macrocal, "fit", *CLOCK, "-o", params, t])
                run([macrocal, "apply", "--params", params, "-o", out, test])
                errs[name] = (sync_errors(out, test_events),
                              sync_errors(out, clean_events))
            totals["all_all"] += errs["all"][0]
            totals["all_wo"] += errs["wo"][0]
            totals["kept_all"] += errs["all"][1]
            totals["kept_wo"] += errs["wo"][1]
            a, b = summary(errs["all"][0]), summary(errs["wo"][0])
            c, d = summary(errs["all"][1]), summary(errs["wo"][1])
            print(f"{s:4} {len(fold_bad):8} | {a['pairs']:6} "
                  f"{a['rmse']:7.1f} / {b['rmse']:7.1f} "
                  f"{a['mean']:7.1f} / {b['mean']:7.1f} | {c['pairs']:6} "
                  f"{c['rmse']:7.1f} / {d['rmse']:7.1f} "
                  f"{c['mean']:7.1f} / {d['mean']:7.1f}")
        a, b = summary(totals["all_all"]), summary(totals["all_wo"])
        c, d = summary(totals["kept_all"]), summary(totals["kept_wo"])
        print(f"all  {'':8} | {a['pairs']:6} {a['rmse']:7.1f} / "
              f"{b['rmse']:7.1f} {a['mean']:7.1f} / {b['mean']:7.1f} | "
              f"{c['pairs']:6} {c['rmse']:7.1f} / {d['rmse']:7.1f} "
              f"{c['mean']:7.1f} / {d['mean']:7.1f}")


if __name__ == "__main__":
    main()
