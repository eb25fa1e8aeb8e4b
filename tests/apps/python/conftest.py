"""Shared pieces of the Python package's tests: the CLI to compare with and
the bundled examples. ctest sets MACROCAL_CLI, MACROCAL_SOURCE_DIR and
PYTHONPATH (the build's python/ folder); run by hand:

    PYTHONPATH=build/release/python MACROCAL_CLI=build/release/apps/macrocal \
        /usr/bin/python3 -m pytest -q tests/apps/python
"""

import os
import pathlib
import subprocess

import pytest

SOURCE_DIR = pathlib.Path(
    os.environ.get("MACROCAL_SOURCE_DIR",
                   pathlib.Path(__file__).resolve().parents[3]))
CLI = pathlib.Path(os.environ.get(
    "MACROCAL_CLI", SOURCE_DIR / "build" / "release" / "apps" / "macrocal"))
CALAMARI = SOURCE_DIR / "examples" / "calamari" / "calamari-seed5.csv"
TEMPERATURE = SOURCE_DIR / "examples" / "temperature" / "array-seed1.csv"


def run_cli(*args, check=True):
    """The CLI's exit code, stdout and stderr."""
    done = subprocess.run([str(CLI), *map(str, args)], capture_output=True,
                          text=True)
    if check and done.returncode != 0:
        raise AssertionError(f"macrocal {' '.join(map(str, args))} failed "
                             f"({done.returncode}): {done.stderr}")
    return done


@pytest.fixture(scope="session")
def cli():
    if not CLI.exists():
        pytest.fail(f"the macrocal program is not at {CLI} (set MACROCAL_CLI)")
    return run_cli
