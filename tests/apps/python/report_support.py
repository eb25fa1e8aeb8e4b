"""Helpers of the report tests: inputs made by the macrocal program, and a
headless Chromium that loads a page and reports what it saw."""

import atexit
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

import pandas as pd

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))

try:
    importlib.import_module("macrocal.report")  # the package on PYTHONPATH
except ImportError:
    # Before the package is installed: the module straight from the tree.
    sys.path.insert(0, os.path.join(ROOT, "apps", "python"))
    importlib.import_module("macrocal.report")


def cli():
    """The macrocal program: $MACROCAL_CLI, else the release build of this tree."""
    path = os.environ.get("MACROCAL_CLI") or os.path.join(ROOT, "build", "release", "apps",
                                                          "macrocal")
    return path if os.path.isfile(path) and os.access(path, os.X_OK) else None


def run(args, cwd):
    proc = subprocess.run([cli()] + args, cwd=cwd, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, check=False)
    if proc.returncode != 0:
        raise AssertionError("macrocal %s failed (%d): %s" % (
            " ".join(args), proc.returncode, proc.stderr.decode("utf-8", "replace")))
    return proc.stdout.decode("utf-8")


# How each case's observations are made and fitted.
CASES = {
    "tof": {"simulate": ["simulate", "calamari", "--seed", "5"],
            "fit": ["--model", "tof", "--unit", "cm"]},
    "clock": {"simulate": ["simulate", "clock", "--seed", "3"], "fit": ["--model", "clock"]},
    "temperature": {"simulate": ["simulate", "temperature", "--seed", "1", "--sensors", "8",
                                 "--groups", "2", "--events", "96"],
                    "fit": ["--model", "temperature"]},
}


def make_inputs(case, folder, compare=True):
    """Simulates, fits, applies, tests for faults and compares in folder; returns
    the pieces as render_html takes them plus the paths."""
    spec = CASES[case]
    os.makedirs(folder, exist_ok=True)
    run(spec["simulate"] + ["-o", "obs.csv"], folder)
    run(["fit"] + spec["fit"] + ["obs.csv", "-o", "p.json"], folder)
    run(["apply", "--params", "p.json", "obs.csv", "-o", "cal.csv"], folder)
    faults = json.loads(run(["faults", "--params", "p.json", "obs.csv", "--format", "json"],
                            folder))
    comparison = None
    if compare:
        comparison = json.loads(run(["compare"] + spec["fit"] + ["obs.csv", "--format", "json"],
                                    folder))
    with open(os.path.join(folder, "p.json"), encoding="utf-8") as f:
        params = json.load(f)
    read = lambda name: pd.read_csv(os.path.join(folder, name), dtype=str,  # noqa: E731
                                    keep_default_na=False)
    return {"params": params, "observations": read("obs.csv"), "calibrated": read("cal.csv"),
            "faults": faults, "comparison": comparison,
            "params_path": os.path.join(folder, "p.json"),
            "data_path": os.path.join(folder, "obs.csv")}


_MADE = {}


def inputs(case):
    """make_inputs(case) once per process, in a folder removed at exit."""
    if case not in _MADE:
        folder = tempfile.mkdtemp(prefix="macrocal-report-%s-" % case)
        atexit.register(shutil.rmtree, folder, True)
        _MADE[case] = make_inputs(case, folder)
    return _MADE[case]


# --------------------------------------------------------------------------
# The browser


def chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


# Injected into a copy of the report only (the report itself has no script):
# once everything has loaded, it writes what it found into the page.
_PROBE = """
<script>
window.addEventListener("load", function () {
  var images = Array.prototype.map.call(document.images, function (img) {
    var r = img.getBoundingClientRect();
    return {id: img.id, complete: img.complete, naturalWidth: img.naturalWidth,
            naturalHeight: img.naturalHeight, left: r.left + window.scrollX,
            top: r.top + window.scrollY, width: r.width, height: r.height};
  });
  var out = document.createElement("pre");
  out.id = "macrocal-probe";
  out.textContent = JSON.stringify({images: images,
    height: document.documentElement.scrollHeight,
    width: document.documentElement.scrollWidth});
  document.body.appendChild(out);
});
</script>
"""


def _chromium(args, profile, timeout=120):
    command = [chromium(), "--headless", "--no-sandbox", "--disable-gpu",
               "--no-first-run", "--disable-extensions", "--user-data-dir=" + profile,
               "--force-device-scale-factor=1", "--hide-scrollbars"] + args
    proc = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          timeout=timeout, check=False)
    return proc.returncode, proc.stdout.decode("utf-8", "replace"), \
        proc.stderr.decode("utf-8", "replace")


def console_messages(page, profile):
    """Loads page (a file) as it is and returns the console messages Chromium logged."""
    url = "file://" + os.path.abspath(page)
    code, _, err = _chromium(["--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000",
                              "--dump-dom", url], profile)
    if code != 0:
        raise AssertionError("chromium failed (%d): %s" % (code, err[-2000:]))
    return [line for line in err.splitlines() if ":CONSOLE" in line]


def probe(page, folder, profile):
    """Loads a copy of page with the probe and returns what the probe found."""
    with open(page, encoding="utf-8") as f:
        text = f.read()
    assert "</body>" in text
    copy = os.path.join(folder, "probe-" + os.path.basename(page))
    with open(copy, "w", encoding="utf-8") as f:
        f.write(text.replace("</body>", _PROBE + "</body>", 1))
    code, dom, err = _chromium(["--window-size=1200,900", "--virtual-time-budget=5000",
                                "--dump-dom", "file://" + copy], profile)
    if code != 0:
        raise AssertionError("chromium failed (%d): %s" % (code, err[-2000:]))
    start = dom.find('<pre id="macrocal-probe">')
    if start < 0:
        raise AssertionError("the probe did not run; the page's DOM:\n" + dom[:2000])
    end = dom.find("</pre>", start)
    import html
    return json.loads(html.unescape(dom[start + len('<pre id="macrocal-probe">'):end]))


def screenshot(page, path, width, height, profile):
    """A screenshot of the whole page (as it is) of width x height CSS pixels."""
    code, _, err = _chromium(["--window-size=%d,%d" % (width, height),
                              "--virtual-time-budget=5000", "--screenshot=" + path,
                              "file://" + os.path.abspath(page)], profile)
    if code != 0 or not os.path.isfile(path):
        raise AssertionError("chromium screenshot failed (%d): %s" % (code, err[-2000:]))
    return path
