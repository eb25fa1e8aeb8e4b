#!/usr/bin/python3
"""Regenerates the PNG figures of docs/report.md with the report's own code.

From the checkout's root, after building the program:

    /usr/bin/python3 docs/images/make_report_figures.py

It fits the bundled examples with build/release/apps/macrocal (or --cli),
applies the fit and runs the fault tests, then draws the figures with
macrocal.report.make_figures and writes them to docs/images/report/ (the same
bytes on every run).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "apps", "python"))

import pandas as pd  # noqa: E402

from macrocal import report  # noqa: E402

EXAMPLES = [
    # (name, data, fit flags, figures to keep)
    ("calamari", "examples/calamari/calamari-seed5.csv", ["--model", "tof", "--unit", "cm"],
     ["truth", "residuals", "estimates", "network"]),
    ("temperature", "examples/temperature/array-seed1.csv", ["--model", "temperature"],
     ["truth", "estimates"]),
]


def run(cli, args, cwd):
    proc = subprocess.run([cli] + args, cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, check=False)
    if proc.returncode != 0:
        sys.exit("make_report_figures: macrocal %s failed: %s" % (
            " ".join(args), proc.stderr.decode("utf-8", "replace")))
    return proc.stdout.decode("utf-8")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cli", default=os.path.join(ROOT, "build", "release", "apps",
                                                      "macrocal"))
    parser.add_argument("--out", default=os.path.join(ROOT, "docs", "images", "report"))
    parser.add_argument("--dpi", type=int, default=80)
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as work:
        for name, data, flags, keep in EXAMPLES:
            src = os.path.join(ROOT, data)
            run(args.cli, ["fit"] + flags + [src, "-o", "p.json"], work)
            run(args.cli, ["apply", "--params", "p.json", src, "-o", "cal.csv"], work)
            faults = json.loads(run(args.cli, ["faults", "--params", "p.json", src,
                                               "--format", "json"], work))
            with open(os.path.join(work, "p.json"), encoding="utf-8") as f:
                params = json.load(f)
            read = lambda p: pd.read_csv(p, dtype=str, keep_default_na=False)  # noqa: E731
            figures = report.make_figures(params, read(src), read(os.path.join(work, "cal.csv")),
                                          faults)
            for fig in figures:
                if fig.key not in keep:
                    continue
                if fig.figure is None:
                    sys.exit("make_report_figures: %s %s: %s" % (name, fig.key, fig.reason))
                path = os.path.join(args.out, "%s-%s.png" % (name, fig.key))
                report.figure_png(fig.figure, path, dpi=args.dpi, colours=64)
                print("make_report_figures: -> %s" % os.path.relpath(path, ROOT))


if __name__ == "__main__":
    main()
