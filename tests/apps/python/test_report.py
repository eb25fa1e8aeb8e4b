"""The report's pure functions on inputs made by the macrocal program."""

import base64
import json
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pandas as pd
import pytest

import report_support as support
from macrocal import report as R

pytestmark = pytest.mark.skipif(support.cli() is None,
                                reason="the macrocal program is not built "
                                       "(build/release/apps/macrocal or $MACROCAL_CLI)")

CASES = ["tof", "clock", "temperature"]


@pytest.fixture(scope="module")
def inputs():
    return support.inputs


_RENDERED = {}


def render(pieces, **overrides):
    args = {k: pieces[k] for k in ("params", "observations", "calibrated", "faults",
                                   "comparison")}
    args.update(overrides)
    if overrides:
        return R.render_html(**args)
    key = pieces["params_path"]
    if key not in _RENDERED:  # the inputs are not changed by any test
        _RENDERED[key] = R.render_html(**args)
    return _RENDERED[key]


def images(text):
    return re.findall(r'<img id="fig-([a-z]+)" src="data:image/svg\+xml;base64,([^"]+)"', text)


@pytest.mark.parametrize("case", CASES)
def test_html_is_self_contained_with_every_figure(inputs, case):
    text = render(inputs(case))
    assert text.startswith("<!DOCTYPE html>")
    assert text.endswith("</html>\n")
    lowered = text.lower()
    assert "<script" not in lowered
    assert "http:" not in lowered and "https:" not in lowered
    assert "url(" not in lowered and "<link" not in lowered
    found = images(text)
    assert [k for k, _ in found] == ["truth", "residuals", "estimates", "network"]
    for key, data in found:
        svg = base64.b64decode(data).decode("utf-8")
        root = ET.fromstring(svg)  # well-formed
        assert root.tag.endswith("svg")
        assert float(root.get("width").rstrip("pt")) > 100
        assert "<image" not in svg  # nothing rasterised or linked
    assert "Not shown" not in text
    for section in ("Notes and warnings", "Comparison of methods"):
        assert section in text


@pytest.mark.parametrize("case", CASES)
def test_same_bytes_every_run(inputs, case, tmp_path):
    pieces = inputs(case)
    first = render(pieces)
    assert R.render_html(pieces["params"], pieces["observations"], pieces["calibrated"],
                         pieces["faults"], pieces["comparison"]) == first
    # A fresh interpreter with another hash seed gives the same bytes.
    folder = os.path.dirname(pieces["params_path"])
    script = (
        "import json,sys,pandas as pd\n"
        "sys.path[:0]=%r\n"
        "import report_support\n"
        "from macrocal import report as R\n"
        "d=%r\n"
        "r=lambda n: pd.read_csv(d+'/'+n,dtype=str,keep_default_na=False)\n"
        "p=json.load(open(d+'/p.json'))\n"
        "sys.stdout.write(R.render_html(p,r('obs.csv'),r('cal.csv'),json.loads(sys.argv[1]),"
        "json.loads(sys.argv[2])))\n" % ([os.path.dirname(__file__)], folder))
    env = dict(os.environ, PYTHONHASHSEED="12345")
    out = subprocess.run([sys.executable, "-c", script, json.dumps(pieces["faults"]),
                          json.dumps(pieces["comparison"])], stdout=subprocess.PIPE,
                         env=env, check=True).stdout.decode("utf-8")
    assert out == first


@pytest.mark.parametrize("case", ["tof", "clock"])
def test_residuals_are_the_fits(inputs, case, tmp_path):
    """The report's residuals equal those macrocal fit --residuals writes."""
    pieces = inputs(case)
    folder = os.path.dirname(pieces["params_path"])
    spec = support.CASES[case]
    support.run(["fit"] + spec["fit"] + ["obs.csv", "-o", str(tmp_path / "p.json"),
                                         "--residuals", str(tmp_path / "res.csv")], folder)
    expected = pd.read_csv(tmp_path / "res.csv")["residual"].to_numpy()
    p = R._Pieces(pieces["params"], pieces["observations"], pieces["calibrated"],
                  pieces["faults"], None)
    got = p.residual.to_numpy()
    scale = float(np.sqrt(np.mean(expected ** 2)))
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(got - expected)) < 1e-6 * scale
    # And the histogram's title says the fit's RMS residual.
    rms = float(np.sqrt(np.mean(got ** 2)))
    assert abs(rms - pieces["params"]["fit"]["rms_residual"]) < 1e-6 * rms


def test_figures_are_matplotlib_figures(inputs):
    from matplotlib.figure import Figure
    pieces = inputs("tof")
    figures = R.make_figures(pieces["params"], pieces["observations"], pieces["calibrated"],
                             pieces["faults"])
    assert [f.key for f in figures] == ["truth", "residuals", "estimates", "network"]
    for f in figures:
        assert isinstance(f.figure, Figure), f
        assert f.caption
    estimates = figures[2].figure
    assert len(estimates.axes) == len(pieces["params"]["parameters"])
    residuals = figures[1].figure
    # One overall panel and one per device.
    assert len(residuals.axes) == 1 + len(pieces["params"]["devices"])


def test_png_same_bytes(inputs, tmp_path):
    pieces = inputs("temperature")
    for run in ("a", "b"):
        for f in R.make_figures(pieces["params"], pieces["observations"], pieces["calibrated"],
                                pieces["faults"]):
            R.figure_png(f.figure, str(tmp_path / ("%s-%s.png" % (f.key, run))), dpi=60)
    for key in ("truth", "residuals", "estimates", "network"):
        a = (tmp_path / ("%s-a.png" % key)).read_bytes()
        assert a[:8] == b"\x89PNG\r\n\x1a\n"
        assert a == (tmp_path / ("%s-b.png" % key)).read_bytes()


def test_flagged_devices_are_marked(inputs):
    pieces = inputs("tof")
    flagged = [f["id"] for f in pieces["faults"]["flagged_devices"]]
    assert flagged, "the seed-5 Calamari fit flags devices (a premise of this test)"
    text = render(pieces)
    table = text[text.index("<h3>Flagged devices</h3>"):]
    for d in flagged:
        assert '<td class="l">%s</td>' % d in table
    p = R._Pieces(pieces["params"], pieces["observations"], pieces["calibrated"],
                  pieces["faults"], None)
    assert sorted(p.flagged) == sorted(set(flagged))
    # Without a fault report nothing is flagged, and the page says so.
    bare = render(pieces, faults=None)
    assert "No fault report was given" in bare
    assert "Flagged devices" not in bare


def test_comparison_table_holds_every_method(inputs):
    pieces = inputs("tof")
    text = render(pieces)
    section = text[text.index('id="comparison"'):]
    for name, m in pieces["comparison"]["methods"].items():
        row = re.search(r'<tr><td class="l">%s</td>(.*?)</tr>' % re.escape(name), section)
        assert row, name
        cells = re.findall(r"<td>(.*?)</td>", row.group(1))
        assert R._fmt(m["train"]["rmse"]) in cells
        assert R._fmt(m["heldout"]["rmse"]) in cells
    assert "No comparison" in render(pieces, comparison=None)
    # The package's DataFrame form is shown as it comes.
    frame = pd.DataFrame({"method": ["none", "joint"], "rmse": [92.5, 11.2]})
    text = render(pieces, comparison=frame)
    assert '<td class="l">joint</td><td>11.2</td>' in text


def test_event_model_comparison_against_truth(inputs):
    pieces = inputs("temperature")
    text = render(pieces)
    assert "vs truth, held out" in text
    # The fit's note on the two separate groups is among the notes.
    for note in pieces["params"]["fit"]["notes"]:
        assert R._e(note) in text


def test_without_truth_the_figures_say_why(inputs):
    pieces = inputs("tof")
    obs = pieces["observations"].drop(columns=["truth"])
    cal = pieces["calibrated"].drop(columns=["truth"])
    text = render(pieces, observations=obs, calibrated=cal)
    assert [k for k, _ in images(text)] == ["estimates", "network"]
    assert text.count('<p class="skip">Not shown:') == 2
    assert "no column &#x27;truth&#x27;" in text


def test_without_applied_calibration(inputs):
    pieces = inputs("clock")
    text = render(pieces, calibrated=None)
    assert [k for k, _ in images(text)] == ["estimates", "network"]
    assert "no applied calibration given" in text


def test_bad_inputs_are_named(inputs):
    pieces = inputs("tof")
    with pytest.raises(R.ReportError, match="not a macrocal parameter file"):
        render(pieces, params={"devices": []})
    with pytest.raises(R.ReportError, match="no column 'calibrated'"):
        render(pieces, calibrated=pieces["observations"])
    # The parameter file of other devices under the same roles.
    renamed = json.loads(json.dumps(pieces["params"]))
    for i, d in enumerate(renamed["devices"]):
        d["id"] = "x%d" % i
    with pytest.raises(R.ReportError, match="no device of column 'transmitter' "
                                            r"\(n0, n0, n0, \.\.\.\) is in the parameter"):
        render(pieces, params=renamed)
    # The parameter file of other devices: no column names them.
    other = json.loads(json.dumps(pieces["params"]))
    for i, d in enumerate(other["devices"]):
        d["id"] = "x%d" % i
    for p in other["parameters"]:
        p["role"] = "nobody"
    with pytest.raises(R.ReportError, match="which column names the devices"):
        render(pieces, params=other)
    clock = inputs("clock")
    with pytest.raises(R.ReportError, match="column 'event'"):
        render(clock, observations=clock["observations"].drop(columns=["event"]),
               calibrated=clock["calibrated"].drop(columns=["event"]))


def test_network_uses_given_positions(inputs):
    pieces = inputs("tof")
    params = pieces["params"]
    ids = [d["id"] for d in params["devices"]]
    positions = pd.DataFrame({"device": ids, "x": np.arange(len(ids), dtype=float),
                              "y": np.zeros(len(ids))})
    figures = R.make_figures(params, pieces["observations"], pieces["calibrated"],
                             pieces["faults"], positions=positions)
    assert "the given positions" in figures[3].caption
    default = R.make_figures(params, pieces["observations"], pieces["calibrated"],
                             pieces["faults"])
    assert "classical MDS of the true distances" in default[3].caption
    clock = inputs("clock")
    events = R.make_figures(clock["params"], clock["observations"], clock["calibrated"],
                            clock["faults"])
    assert "a circle in device order" in events[3].caption


def test_mds_recovers_the_true_geometry(inputs):
    """On the Calamari grid the MDS layout reproduces the true distances."""
    pieces = inputs("tof")
    p = R._Pieces(pieces["params"], pieces["observations"], pieces["calibrated"],
                  pieces["faults"], None)
    order = sorted(p.devices, key=R._natural_key)
    edges = R._edges(p)
    xy, how = R._layout(p, order, edges)
    assert how.startswith("classical MDS")
    index = {d: i for i, d in enumerate(order)}
    worst = 0.0
    for (a, b), (_, total, k) in edges.items():
        d = float(np.hypot(*(xy[index[a]] - xy[index[b]])))
        worst = max(worst, abs(d - total / k) / (total / k))
    assert worst < 0.01


@pytest.mark.parametrize("case", ["tof", "clock"])
def test_frames_with_numbers_as_numbers(inputs, case):
    """DataFrames whose columns pandas typed (as the package may give them) work too."""
    pieces = inputs(case)
    folder = os.path.dirname(pieces["params_path"])
    obs = pd.read_csv(os.path.join(folder, "obs.csv"))
    cal = pd.read_csv(os.path.join(folder, "cal.csv"))
    assert cal["calibrated"].dtype == float
    text = render(pieces, observations=obs, calibrated=cal)
    assert [k for k, _ in images(text)] == ["truth", "residuals", "estimates", "network"]
