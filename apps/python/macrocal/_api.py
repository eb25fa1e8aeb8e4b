"""The entry points: fit, apply, compare, faults, simulate, models.

Each builds the library's request as the command line does from its flags
and calls the library in-process (macrocal_native); nothing runs the
`macrocal` program.
"""

import json
import os

import numpy as np
import pandas as pd

from . import macrocal_native as _native
from ._errors import InputError, _check
from ._input import Inputs, is_path, read_csv_file, read_csv_text
from ._results import FaultResult, FitResult, Simulation

# options= keys (the command line's flags, '-' as '_') by entry point.
_CALIBRATION_KEYS = {"reference", "reference_receiver", "loss_tuning",
                     "strict", "uncertainty", "solver", "solver_tolerance",
                     "sigma_from_weights", "hold_file", "prior_file",
                     "anchors"}
_FIT_KEYS = _CALIBRATION_KEYS | {"alpha", "max_rounds"}
_COMPARE_KEYS = {"reference", "reference_receiver", "hold_file",
                 "prior_file"}
_FAULT_KEYS = {"reference", "reference_receiver", "uncertainty", "solver",
               "solver_tolerance", "sigma_from_weights", "hold_file",
               "anchors", "sigma"}


def _options(options, allowed, where):
    options = dict(options or {})
    unknown = sorted(set(options) - allowed)
    if unknown:
        raise InputError(
            f"{where}: unknown option{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(unknown)} (options= takes: "
            f"{', '.join(sorted(allowed))})", "invalid_argument")
    return options


def _json_value(value):
    # numpy scalars and arrays, paths: what json cannot write by itself.
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    raise InputError(f"cannot pass {type(value).__name__} ({value!r}) as an "
                     "option", "invalid_argument")


def _dumps(request):
    return json.dumps(request, default=_json_value)


def _where_value(value):
    """A value as the cells of a DataFrame are written (true/false, repr of
    a float), so that a condition matches the cell it names."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return str(value)


def _where(where):
    """`where` as `--where` takes it: "COLUMN=VALUE", a list of them, or a
    dict {column: value}; every condition must hold for a row to be used."""
    if where is None:
        return []
    if isinstance(where, str):
        return [where]
    if isinstance(where, dict):
        return ["%s=%s" % (k, _where_value(v)) for k, v in where.items()]
    if isinstance(where, (list, tuple)) and all(isinstance(w, str) for w in where):
        return list(where)
    raise InputError("where must be \"COLUMN=VALUE\", a list of them or a dict "
                     "{column: value}", "invalid_argument")


def _texts(**values):
    """Arguments that name something (model, method, ...) must be texts."""
    for key, value in values.items():
        if value is not None and not isinstance(value, str):
            raise InputError(f"{key} must be a text, not "
                             f"{type(value).__name__} ({value!r})",
                             "invalid_argument")


def _model_options(unit, model_options):
    out = dict(model_options)
    if unit is not None:
        out["unit"] = unit
    return out


def _constraints(request, inputs, hold, prior, options):
    """Holds and priors: a spec ("n3:tx_bias=0"), a list of specs, or a
    table (DataFrame / dict: device,parameter[,value] for holds,
    device,parameter,mean,sigma for priors); hold_file, prior_file and
    anchors in `options` as paths or tables (anchors: a FitResult, a
    parameter-file dict or a path)."""
    for key, value, table_key in (("hold", hold, "hold_file"),
                                  ("prior", prior, "prior_file")):
        if value is None:
            continue
        if isinstance(value, str):
            request[key] = [value]
        elif isinstance(value, (list, tuple)) and all(
                isinstance(v, str) for v in value):
            request[key] = list(value)
        else:
            if table_key in options:
                raise InputError(
                    f"{key}= as a table and options['{table_key}'] exclude "
                    "each other", "invalid_argument")
            request[table_key], _ = inputs.table(value, f"{key} DataFrame")
    for key in ("hold_file", "prior_file"):
        if key in options:
            request[key], _ = inputs.table(options.pop(key),
                                           f"{key.split('_')[0]} DataFrame")
    if "anchors" in options:
        request["anchors"] = inputs.parameters(options.pop("anchors"),
                                               "anchors")


def _data(inputs, data):
    """(path, DataFrame of the rows or None) for the observations."""
    if is_path(data):
        return os.fspath(data), None
    if not isinstance(data, (pd.DataFrame, dict)):
        raise InputError(
            "data: expected a pandas DataFrame, a dict of columns (numpy "
            "arrays or lists) or a path to a CSV file, not "
            f"{type(data).__name__}", "invalid_argument")
    name = "DataFrame" if isinstance(data, pd.DataFrame) else "arrays"
    return inputs.table(data, name)


def fit(data, model=None, method=None, unit=None, gauge=None, loss=None,
        options=None, hold=None, prior=None, aggregate=None, positions=None,
        exclude_faults=False, where=None, **model_options):
    """Fits a model to observations, as `macrocal fit` does.

    data:     a DataFrame, a dict of columns (numpy arrays or lists) or a path
              to a CSV file, in the model's input format.
    model:    "tof", "tof-full", "rssi", "clock", "temperature", ...
              (macrocal.models()); None: the registry's default.
    method:   "joint", "none", "uniform", "iterative", "mean", "auto",
              "reference" (as the model supports); None: the model's default.
    unit:     the model's unit option (e.g. "cm" for tof).
    gauge:    "sum-to-zero" (default) or "reference".
    loss:     "squared" (default), "huber", "cauchy" or "tukey".
    options:  dict of the other flags of `fit`: reference,
              reference_receiver, loss_tuning, strict, uncertainty, solver,
              solver_tolerance, sigma_from_weights, hold_file, prior_file,
              anchors, alpha and max_rounds (with exclude_faults).
    hold:     "DEVICE[:PARAMETER][=VALUE]", a list of them, or a table
              device,parameter[,value].
    prior:    "DEVICE:PARAMETER=MEAN,SIGMA", a list of them, or a table
              device,parameter,mean,sigma.
    aggregate: "none", "mean" or "median" (pair models).
    positions: known positions (anchors) as a path or a table device,x,y[,z]:
              joint localisation and calibration.
    exclude_faults: detect faults first and fit without the readings
              excluded.
    where:    only the rows where every condition holds, as `--where`:
              "channel=11", a list of them or a dict {"channel": 11}.
    **model_options: the model's options (tie_tx_rx=True, fixed_gain=True,
              ...), checked against the registry as the command line
              checks its flags.

    Returns a FitResult; raises macrocal.InputError for bad input or
    arguments and macrocal.Error when the fit fails.
    """
    _texts(model=model, method=method, unit=unit, gauge=gauge, loss=loss,
           aggregate=aggregate)
    options = _options(options, _FIT_KEYS, "fit")
    inputs = Inputs()
    path, frame = _data(inputs, data)
    request = {"model": model or "", "input": path,
               "model_options": _model_options(unit, model_options),
               "method": method or "", "exclude_faults": bool(exclude_faults),
               "where": _where(where)}
    if gauge is not None:
        request["gauge"] = gauge
    if loss is not None:
        request["loss"] = loss
    if aggregate is not None:
        request["aggregate"] = aggregate
    if positions is not None:
        request["positions"], _ = inputs.table(positions, "positions DataFrame")
    _constraints(request, inputs, hold, prior, options)
    if not exclude_faults and ({"alpha", "max_rounds"} & set(options)):
        raise InputError("alpha and max_rounds go with exclude_faults=True",
                         "invalid_argument")
    request.update(options)
    native = _check(_native.fit(_dumps(request)))
    return FitResult(native, frame)


def apply(params, data, column="calibrated", where=None):
    """Calibrates readings with a parameter file, as `macrocal apply` does.

    params: a FitResult, a dict (a parameter file) or a path to one.
    data:   a DataFrame, a dict of columns or a path to a CSV file.

    Returns a DataFrame: every input column and `column`, the calibrated
    value (NaN where there is none; the reasons are warnings in
    .attrs["warnings"]).  From a DataFrame the input columns are the
    DataFrame's own.
    """
    inputs = Inputs()
    params_path = inputs.parameters(params)
    path, frame = _data(inputs, data)
    native = _check(_native.apply(params_path, path, str(column), _where(where)))
    table = read_csv_text(native["csv"])
    if frame is not None and len(frame) == len(table):
        out = frame.reset_index(drop=True).copy()
        out[column] = table[column].to_numpy()
    else:
        out = table
    out.attrs["warnings"] = list(native["warnings"])
    out.attrs["uncalibrated"] = int(native["uncalibrated"])
    out.attrs["csv"] = native["csv"]
    return out


def _folds(folds):
    """`folds` as `compare --folds` takes it: an int, "blocked" or
    "blocked:K"."""
    if isinstance(folds, bool):
        raise InputError("folds must be a number, blocked or blocked:K",
                         "invalid_argument")
    if isinstance(folds, int):
        return folds, False
    text = str(folds)
    if text == "blocked":
        return 5, True
    if text.startswith("blocked:") and text[8:].isdigit():
        return int(text[8:]), True
    if text.isdigit():
        return int(text), False
    raise InputError(
        f"--folds must be a number, blocked or blocked:K, not '{text}'",
        "invalid_argument")


def compare(data, model=None, methods=None, folds=5, unit=None, gauge=None,
            loss=None, seed=1, aggregate=None, positions=None, hold=None,
            prior=None, options=None, where=None, **model_options):
    """Compares the model's methods on observations with a known answer, as
    `macrocal compare` does: error on the data fitted (train) and held out
    (k-fold).

    methods:   list of method names (default: every method of the model).
    folds:     k (0: no held-out evaluation), or "blocked"/"blocked:K"
               (event models).
    positions: one more row per positions table or file (joint
               localisation), a path/table or a list of them.
    options:   reference, reference_receiver, hold_file, prior_file.
    where:     only the rows where every condition holds (as in fit).

    Returns a DataFrame with one row per method (the label, and the keys of
    `macrocal compare --format json` flattened: train_rmse,
    heldout_avg_rel_error, ...); .attrs holds the rest of that JSON (input,
    model, observations, unit, error, ...), "json" (all of it, a dict) and
    "text" (the table `compare` prints).
    """
    _texts(model=model, unit=unit, gauge=gauge, loss=loss,
           aggregate=aggregate)
    options = _options(options, _COMPARE_KEYS, "compare")
    inputs = Inputs()
    path, _ = _data(inputs, data)
    k, blocked = _folds(folds)
    request = {"model": model or "", "input": path,
               "model_options": _model_options(unit, model_options),
               "folds": k, "blocked": blocked, "seed": int(seed),
               "where": _where(where)}
    if methods is not None:
        # A list, or one text of comma-separated names (as --methods).
        request["methods"] = (methods.split(",") if isinstance(methods, str)
                              else list(methods))
    if gauge is not None:
        request["gauge"] = gauge
    if loss is not None:
        request["loss"] = loss
    if aggregate is not None:
        request["aggregate"] = aggregate
    if positions is not None:
        many = positions if isinstance(positions, (list, tuple)) else [positions]
        request["positions"] = [inputs.table(p, "positions DataFrame")[0]
                                for p in many]
    _constraints(request, inputs, hold, prior, options)
    request.update(options)
    native = _check(_native.compare(_dumps(request)))
    result = json.loads(native["json"])
    rows = []
    for label, entry in result.get("methods", {}).items():
        row = {"method": label}
        for key, value in entry.items():
            if isinstance(value, dict):
                for inner, v in value.items():
                    row[f"{key}_{inner}"] = v
            else:
                row[key] = value
        rows.append(row)
    frame = pd.DataFrame(rows)
    for key, value in result.items():
        if key != "methods":
            frame.attrs[key] = value
    frame.attrs["json"] = result
    frame.attrs["text"] = native["text"]
    return frame


def faults(data, model=None, params=None, alpha=0.01, max_rounds=50,
           unit=None, gauge=None, hold=None, options=None, where=None,
           **model_options):
    """Flags misbehaving devices and readings, as `macrocal faults` does:
    the joint fit's global chi-square test, w-tests per reading, exclusion
    one at a time.

    params: a FitResult, a parameter-file dict or a path: test the readings
            against that calibration without refitting
            (`faults --params`); model and model options then default to
            the file's (those given must agree with it).
    alpha:  the family-wise false-alarm rate of each family of tests.
    options: reference, reference_receiver, uncertainty, solver,
            solver_tolerance, sigma_from_weights, hold_file, anchors;
            with params: sigma = "calibration" (default), "weights" or
            "data".
    where:  only the rows where every condition holds (as in fit).

    Returns a FaultResult.
    """
    _texts(model=model, unit=unit, gauge=gauge)
    options = _options(options, _FAULT_KEYS, "faults")
    inputs = Inputs()
    path, frame = _data(inputs, data)
    request = {"model": model or "", "input": path,
               "model_options": _model_options(unit, model_options),
               "alpha": float(alpha), "max_rounds": int(max_rounds),
               "where": _where(where)}
    if gauge is not None:
        request["gauge"] = gauge
    if params is not None:
        if hold is not None or {"hold_file", "anchors"} & set(options) or \
                max_rounds != 50:
            raise InputError(
                "params= tests against a calibration without refitting: "
                "hold, hold_file, anchors and max_rounds do not apply",
                "invalid_argument")
        request["params"] = inputs.parameters(params)
        if options.get("sigma") == "data" and options.get("sigma_from_weights"):
            raise InputError("sigma='data' and sigma_from_weights exclude each "
                             "other", "invalid_argument")
        if options.pop("sigma_from_weights", False):
            options.setdefault("sigma", "weights")
    elif "sigma" in options:
        raise InputError(
            "sigma= goes with params= (without it sigma is estimated from the "
            "data unless sigma_from_weights)", "invalid_argument")
    _constraints(request, inputs, hold, None, options)
    request.update(options)
    native = _check(_native.faults(_dumps(request)))
    if frame is None and is_path(data):
        frame = read_csv_file(path)
    return FaultResult(native, frame)


def _simulator(layout):
    for entry in _registry()["layouts"]:
        if entry["layout"] == layout:
            return entry
    return None


def simulate(layout, seed=1, **options):
    """Simulates a test network, as `macrocal simulate LAYOUT` does.

    layout:  "calamari", "grid", "random", "clock", "temperature", "array"
             (macrocal.models() lists them with their options).
    seed:    the random seed (the same options give the same observations).
    **options: the layout's options, and fault injection options
             (fault="bias", ...).

    Returns a Simulation (.observations, .truth, .positions).
    """
    layout_options = {}
    fault_options = {}
    fault_names = {o["name"] for o in _registry()["fault_injection"]}
    entry = _simulator(layout)
    layout_names = ({o["name"] for o in entry["options"]}
                    if entry is not None else set())
    for key, value in options.items():
        if key in fault_names and key not in layout_names:
            fault_options[key] = value
        else:
            layout_options[key] = value
    if entry is None or "seed" in layout_names:
        layout_options["seed"] = seed
    native = _check(_native.simulate(layout, _dumps(layout_options),
                                     _dumps(fault_options)))
    return Simulation(native, entry["model"] if entry else None)


_REGISTRY = None


def _registry():
    global _REGISTRY
    if _REGISTRY is None:
        _REGISTRY = json.loads(_check(_native.models())["json"])
    return _REGISTRY


def models():
    """The registry: a list of dicts, one per model (name, kind, summary,
    methods, parameters, options) and one per simulator layout (layout,
    model, summary, options), each with "type": "model" or "layout"."""
    out = []
    for m in _registry()["models"]:
        out.append(dict(m, type="model"))
    for s in _registry()["layouts"]:
        out.append(dict(s, type="layout"))
    return out


def default_model():
    """The model used when none is named."""
    return _registry()["default_model"]
