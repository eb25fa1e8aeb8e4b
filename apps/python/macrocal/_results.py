"""The result classes: what a fit, a fault test and a simulation return."""

import json

import numpy as np
import pandas as pd

from . import macrocal_native as _native
from ._errors import _check
from ._input import read_csv_text, read_exact_csv_text


def parameters_frame(params):
    """The parameters of a parameter file (dict) as a long DataFrame: one row
    per device and parameter, in the model's parameter order, with columns
    device, parameter, value, sigma (NaN where none), unit, status."""
    order = [p["name"] for p in params.get("parameters", [])]
    rows = []
    for device in params.get("devices", []):
        values = device.get("parameters", {})
        names = [n for n in order if n in values]
        names += [n for n in values if n not in order]
        for name in names:
            p = values[name]
            rows.append({
                "device": device.get("id"),
                "parameter": name,
                "value": p.get("value", np.nan),
                "sigma": p.get("sigma", np.nan),
                "unit": p.get("unit"),
                "status": p.get("status"),
            })
    columns = ["device", "parameter", "value", "sigma", "unit", "status"]
    frame = pd.DataFrame(rows, columns=columns)
    for c in ("value", "sigma"):
        frame[c] = frame[c].astype(float)
    return frame


def wide_frame(long):
    """One row per device: device, then every parameter's value and its
    sigma as `<parameter>_sigma`, in the model's order."""
    names = list(dict.fromkeys(long["parameter"]))
    devices = list(dict.fromkeys(long["device"]))
    out = pd.DataFrame({"device": devices})
    for name in names:
        part = long[long["parameter"] == name].set_index("device")
        out[name] = out["device"].map(part["value"]).astype(float)
        out[name + "_sigma"] = out["device"].map(part["sigma"]).astype(float)
    return out


def _attach_rows(frame, table):
    """`table` (the library's CSV of input rows plus new columns) with the
    input rows taken from `frame` when it is the same table (its dtypes
    kept); `table` itself otherwise."""
    if frame is None or len(frame) != len(table):
        return table
    out = frame.reset_index(drop=True).copy()
    for column in table.columns:
        if column not in out.columns:
            out[column] = table[column].to_numpy()
    return out


class FitResult:
    """The outcome of macrocal.fit: the library's parameter file, report
    and residuals.

    Attributes:
      parameters       DataFrame: device, parameter, value, sigma, unit, status
      parameters_wide  DataFrame: one row per device, <parameter> and
                       <parameter>_sigma columns
      residuals        DataFrame: every input row with its residual (and
                       robust_weight for pair models); None after aggregate=
      notes            list of str: the fit's notes and warnings
      statistics       dict: the parameter file's "fit" section (rms_residual,
                       chi2, degrees_of_freedom, observations, unknowns, ...)
                       plus rms, dof and devices
      text             str: the report `macrocal fit` prints
      json             dict: the parameter file `macrocal fit -o` writes
      json_text        str: that file's exact text
      positions        DataFrame (joint localisation) or None
      model, method    str
      faults           dict (exclude_faults=True: the fault report) or None
    """

    def __init__(self, native, frame):
        self.json_text = native["parameters_json"]
        self.json = json.loads(self.json_text)
        self.text = native["text"]
        self.model = native["model"]
        self.method = native["method"]
        self.residual_unit = native["residual_unit"]
        self.stages = list(native["stages"])
        self.parameters = parameters_frame(self.json)
        self.parameters_wide = wide_frame(self.parameters)
        self.notes = list(native["notes"])
        if native["excluded_summary"]:
            self.notes.insert(0, native["excluded_summary"])
        fit = dict(self.json.get("fit", {}))
        fit.setdefault("rms", fit.get("rms_residual"))
        fit.setdefault("dof", fit.get("degrees_of_freedom"))
        fit.setdefault("devices", len(self.json.get("devices", [])))
        self.statistics = fit
        self.parameters_csv = native["parameters_csv"]
        rows = native["residuals_csv"]
        self.residuals = (None if rows is None
                          else _attach_rows(frame, read_csv_text(rows)))
        positions = native["positions_csv"]
        self.positions = None if positions is None else read_csv_text(positions)
        faults = native["faults_json"]
        self.faults = None if faults is None else json.loads(faults)

    def save(self, path):
        """Writes the parameter file to `path` as `macrocal fit -o` does: the
        same bytes, atomically (a temporary file renamed over it)."""
        _check(_native.write_file_atomically(str(path), self.json_text))

    def __repr__(self):
        s = self.statistics
        return (f"<macrocal.FitResult {self.model} {self.method}: "
                f"{s.get('observations')} observations, {s.get('devices')} "
                f"devices, RMS residual {s.get('rms_residual')} "
                f"{self.residual_unit}>")


class FaultResult:
    """The outcome of macrocal.faults.

    Attributes:
      devices   DataFrame: the flagged devices (id, role, kind, statistic,
                readings, p_value, effect, unit)
      readings  DataFrame: every reading tested: the input row, its line,
                residual, w (the standardised residual), redundancy, and
                whether it was excluded and is flagged
      events    DataFrame: events excluded whole (event models)
      text      str: the report `macrocal faults` prints
      json      dict: `macrocal faults --format json`
      passed    bool: the final global test passed
    """

    def __init__(self, native, frame):
        self.json_text = native["json"]
        self.json = json.loads(self.json_text)
        self.text = native["text"]
        columns = ["id", "role", "kind", "statistic", "readings", "p_value",
                   "effect", "unit"]
        self.devices = pd.DataFrame(self.json.get("flagged_devices", []))
        for c in columns:
            if c not in self.devices.columns:
                self.devices[c] = pd.Series(dtype=object)
        self.events = pd.DataFrame(self.json.get("flagged_events", []))
        flagged = {r["line"] for r in self.json.get("flagged_observations", [])}
        lines = np.asarray(native["lines"], dtype=np.int64)
        tests = pd.DataFrame({
            "line": lines,
            "residual": np.asarray(native["residual"], dtype=float),
            "w": np.asarray(native["standardised_residual"], dtype=float),
            "redundancy": np.asarray(native["redundancy"], dtype=float),
            "excluded": np.asarray(native["excluded"], dtype=bool),
        })
        tests["flagged"] = tests["line"].isin(flagged)
        if frame is not None:
            # A DataFrame's row i is line i + 2.
            rows = frame.reset_index(drop=True).iloc[lines - 2].reset_index(drop=True)
            tests = pd.concat([rows, tests], axis=1)
        self.readings = tests
        final = self.json.get("final", self.json.get("global", {}))
        self.passed = bool(final.get("passed", True))

    def __repr__(self):
        return (f"<macrocal.FaultResult: {len(self.devices)} flagged devices, "
                f"{int(self.readings['flagged'].sum())} flagged readings>")


class Simulation:
    """The outcome of macrocal.simulate.

    Attributes:
      observations  DataFrame in the model's input format (fit takes it)
      csv           str: the same as `macrocal simulate -o` writes it
      truth         dict: the true parameters (`--truth-params`)
      positions     DataFrame device,x,y (`--positions-out`) or None
      model         str: the model whose input it is
    """

    def __init__(self, native, model):
        self.csv = native["csv"]
        self.observations = read_exact_csv_text(self.csv)
        self.truth_text = native["truth_json"]
        self.truth = json.loads(self.truth_text)
        positions = native["positions_csv"]
        self.positions = read_csv_text(positions) if positions else None
        self.model = model

    def __repr__(self):
        return (f"<macrocal.Simulation {self.model}: "
                f"{len(self.observations)} observations>")
