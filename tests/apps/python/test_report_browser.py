"""The report in a real browser: headless Chromium loads it with no console
message, every image loads with a size, and a screenshot shows every figure."""

import os

import numpy as np
import pytest

import report_support as support
from macrocal import report as R

pytestmark = [
    pytest.mark.skipif(support.cli() is None, reason="the macrocal program is not built"),
    pytest.mark.skipif(support.chromium() is None,
                       reason="chromium is not installed (apps/scripts/setup.sh installs it)"),
]


def _write_report(case, folder):
    pieces = support.inputs(case)
    text = R.render_html(pieces["params"], pieces["observations"], pieces["calibrated"],
                         pieces["faults"], pieces["comparison"])
    page = os.path.join(folder, "report.html")
    R.write_atomically(page, text)
    return page


def _content(shot, box):
    """Share of non-white pixels and distinct colours inside box of the screenshot."""
    left, top = int(round(box["left"])), int(round(box["top"]))
    right, bottom = int(round(box["left"] + box["width"])), int(round(box["top"] + box["height"]))
    region = shot[top:bottom, left:right, :3]
    assert region.size, box
    non_white = float(np.mean(np.any(region < 0.94, axis=2)))
    colours = len(np.unique((region * 255).astype(np.uint8).reshape(-1, 3), axis=0))
    return non_white, colours


def check_page(page, folder):
    """Loads page in Chromium; returns (console messages, probe result, screenshot)."""
    import matplotlib.image
    profile = os.path.join(folder, "chromium-profile")
    messages = support.console_messages(page, profile)
    found = support.probe(page, folder, profile)
    height = min(int(found["height"]) + 20, 16000)
    shot_path = support.screenshot(page, os.path.join(folder, "screenshot.png"), 1200, height,
                                   profile)
    return messages, found, matplotlib.image.imread(shot_path)


@pytest.mark.parametrize("case", ["tof", "clock", "temperature"])
def test_chromium_shows_every_figure(case, tmp_path):
    page = _write_report(case, str(tmp_path))
    messages, found, shot = check_page(page, str(tmp_path))
    assert messages == []
    assert [i["id"] for i in found["images"]] == ["fig-truth", "fig-residuals", "fig-estimates",
                                                  "fig-network"]
    assert found["height"] < 16000, "the screenshot holds the whole page"
    for image in found["images"]:
        assert image["complete"], image
        assert image["naturalWidth"] > 100 and image["naturalHeight"] > 100, image
        assert image["width"] > 100 and image["height"] > 100, image
        non_white, colours = _content(shot, image)
        # A plot: axes, text and markers in several colours on white.
        assert 0.01 < non_white < 0.9, (image["id"], non_white)
        assert colours > 20, (image["id"], colours)


def test_the_check_sees_a_broken_page(tmp_path):
    """The same check fails on a page with a broken image and a console error."""
    page = str(tmp_path / "broken.html")
    with open(page, "w", encoding="utf-8") as f:
        f.write('<!DOCTYPE html><html><body><p>broken</p>'
                '<img id="fig-bad" src="data:image/svg+xml;base64,AAAA" width="300" '
                'height="200"><script>console.error("broken page")</script></body></html>')
    messages, found, _ = check_page(page, str(tmp_path))
    assert any("broken page" in m for m in messages)
    (image,) = found["images"]
    assert image["naturalWidth"] == 0 and image["naturalHeight"] == 0
