"""The notebook-style example of docs/examples runs, and says what it finds."""

import os
import pathlib
import subprocess
import sys

import macrocal
from conftest import SOURCE_DIR


def test_calamari_comparison_example_runs(tmp_path):
    script = SOURCE_DIR / "docs" / "examples" / "calamari_comparison.py"
    env = dict(os.environ)
    env["MPLBACKEND"] = "Agg"
    # The package this test imports, wherever PYTHONPATH pointed.
    package = pathlib.Path(macrocal.__file__).resolve().parent.parent
    env["PYTHONPATH"] = os.pathsep.join(
        [str(package)] + [p for p in [env.get("PYTHONPATH")] if p])
    done = subprocess.run([sys.executable, str(script)], capture_output=True,
                          text=True, cwd=tmp_path, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    # The five methods of the paper, the joint fit best on held-out pairs.
    for method in ("none", "uniform", "iterative", "mean", "joint"):
        assert f"\n{method}" in out or out.startswith(method), method
    assert "best held-out: joint" in out
