"""report() and python3 -m macrocal.report: the pieces gathered with the
package, the file written atomically, bad input named."""

import os
import subprocess
import sys

import pytest

import report_support as support
from macrocal import report as R

import macrocal

HAS_PACKAGE = all(callable(getattr(macrocal, n, None)) for n in ("apply", "faults", "compare"))
needs_package = pytest.mark.skipif(not HAS_PACKAGE, reason="the macrocal package is not built")
needs_cli = pytest.mark.skipif(support.cli() is None, reason="the macrocal program is not built")


def run_module(args, cwd):
    path = os.path.dirname(os.path.dirname(os.path.abspath(R.__file__)))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([path] + [p for p in env.get("PYTHONPATH", "").split(
        os.pathsep) if p])
    proc = subprocess.run([sys.executable, "-m", "macrocal.report"] + args, cwd=cwd, env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, check=False)
    return proc.returncode, proc.stderr.decode("utf-8", "replace")


@pytest.fixture(scope="module")
def tof(tmp_path_factory):
    if support.cli() is None:
        pytest.skip("the macrocal program is not built")
    return support.inputs("tof")


def test_usage_errors(tmp_path):
    code, err = run_module(["--params", "p.json", "obs.csv"], str(tmp_path))
    assert code == 2 and "-o/--output" in err
    assert os.listdir(str(tmp_path)) == []


def test_bad_parameter_file_is_named_with_line_and_column(tmp_path):
    (tmp_path / "bad.json").write_text('{"model":\n  {"name": tof}}\n')
    (tmp_path / "obs.csv").write_text("transmitter,receiver,measured\na,b,1\n")
    code, err = run_module(["--params", "bad.json", "obs.csv", "-o", "out.html"], str(tmp_path))
    assert code == 1
    assert "macrocal report: error: bad.json:2:12: not JSON" in err
    (tmp_path / "list.json").write_text("[1, 2]\n")
    code, err = run_module(["--params", "list.json", "obs.csv", "-o", "out.html"], str(tmp_path))
    assert code == 1 and "list.json: not a macrocal parameter file" in err
    code, err = run_module(["--params", "absent.json", "obs.csv", "-o", "out.html"],
                           str(tmp_path))
    assert code == 1 and "absent.json: cannot read" in err
    assert not (tmp_path / "out.html").exists()


@needs_cli
def test_never_over_an_input(tof):
    folder = os.path.dirname(tof["params_path"])
    for target in ("obs.csv", "p.json", "./p.json"):
        before = open(os.path.join(folder, target), "rb").read()
        code, err = run_module(["--params", "p.json", "obs.csv", "-o", target], folder)
        assert code == 1 and "would overwrite an input" in err
        assert open(os.path.join(folder, target), "rb").read() == before


@needs_cli
def test_missing_data_is_named(tof):
    folder = os.path.dirname(tof["params_path"])
    code, err = run_module(["--params", "p.json", "absent.csv", "-o", "out.html"], folder)
    assert code == 1 and "absent.csv" in err
    assert not os.path.exists(os.path.join(folder, "out.html"))


def test_write_atomically_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "out.html"
    target.write_text("old")
    R.write_atomically(str(target), "new\n")
    assert target.read_text() == "new\n"
    assert sorted(os.listdir(str(tmp_path))) == ["out.html"]


@needs_package
@needs_cli
def test_module_writes_the_report_of_the_pieces(tof):
    folder = os.path.dirname(tof["params_path"])
    code, err = run_module(["--params", "p.json", "obs.csv", "-o", "report.html"], folder)
    assert code == 0, err
    text = open(os.path.join(folder, "report.html"), encoding="utf-8").read()
    assert text.count('<img id="fig-') == 4
    assert "Comparison of methods" in text and "No comparison" not in text
    # The comparison as `compare` prints it (fitted / held out, in %), not
    # the package's DataFrame column by column.
    assert "held out" in text and "avg rel err" in text
    assert "train_avg_rel_error" not in text
    code, err = run_module(["--params", "p.json", "obs.csv", "-o", "again.html"], folder)
    assert code == 0, err
    assert open(os.path.join(folder, "again.html"), encoding="utf-8").read() == text
    code, err = run_module(["--params", "p.json", "obs.csv", "-o", "bare.html", "--no-compare"],
                           folder)
    assert code == 0, err
    bare = open(os.path.join(folder, "bare.html"), encoding="utf-8").read()
    assert "No comparison of methods" in bare
    assert [n for n in os.listdir(folder) if n.startswith(".report-")] == []


@needs_package
@needs_cli
def test_report_function(tof, tmp_path):
    out = str(tmp_path / "r.html")
    assert R.report(tof["params_path"], tof["data_path"], out, compare=False) == out
    text = open(out, encoding="utf-8").read()
    assert text.count('<img id="fig-') == 4
