"""Observations and other inputs held in memory, for the library's readers.

A DataFrame (or a dict of columns) becomes CSV text held under a name
(memory_input.h), which every reader of the library reads as it reads a
file: the same checks, the same messages, with the name in place of a file
name ("DataFrame:5:3: ...": line = row position + 2).  Floats are written
with ``repr`` (the shortest text that reads back as the same double), so a
DataFrame read with ``float_precision="round_trip"`` fits exactly as its
file does.
"""

import io
import json
import math
import os

import numpy as np
import pandas as pd

from . import macrocal_native as _native
from ._errors import InputError


def _escape(field):
    # As CsvEscape: quoted when a separator, a quote or a line break is
    # inside, or blanks at either end.
    if (any(c in field for c in ',"\r\n')
            or (field and (field[0] in " \t" or field[-1] in " \t"))):
        return '"' + field.replace('"', '""') + '"'
    return field


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return "" if math.isnan(v) else repr(v)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if value is pd.NA or value is pd.NaT:
        return ""
    return _escape(str(value))


def _column_texts(series):
    """The cells of one column as CSV fields."""
    dtype = series.dtype
    if pd.api.types.is_float_dtype(dtype):
        values = series.to_numpy(dtype=np.float64, na_value=np.nan).tolist()
        return ["" if v != v else repr(v) for v in values]
    if pd.api.types.is_bool_dtype(dtype) and not pd.api.types.is_object_dtype(dtype):
        return ["" if v is pd.NA else ("true" if v else "false")
                for v in series.tolist()]
    if pd.api.types.is_integer_dtype(dtype):
        return ["" if v is pd.NA else str(int(v)) for v in series.tolist()]
    return [_cell(v) for v in series.tolist()]


def to_frame(data, what="data"):
    """A DataFrame of `data`: a DataFrame, or a dict of equal-length numpy
    arrays or lists (column name -> values)."""
    if isinstance(data, pd.DataFrame):
        return data
    if isinstance(data, dict):
        try:
            return pd.DataFrame({str(k): np.asarray(v) if not isinstance(v, list) else v
                                 for k, v in data.items()})
        except ValueError as e:
            raise InputError(f"{what}: the columns cannot form a table ({e})",
                             "invalid_argument") from None
    raise InputError(
        f"{what}: expected a pandas DataFrame, a dict of columns (numpy arrays "
        f"or lists) or a path to a CSV file, not {type(data).__name__}",
        "invalid_argument")


def frame_to_csv(frame):
    """The CSV text of `frame` as the readers read it: a header of the column
    names, one line per row (the index is not written)."""
    header = ",".join(_escape(str(c)) for c in frame.columns)
    if len(frame.columns) == 0:
        return header + "\n"
    columns = [_column_texts(frame.iloc[:, j]) for j in range(frame.shape[1])]
    lines = [header]
    lines.extend(",".join(row) for row in zip(*columns))
    return "\n".join(lines) + "\n"


def is_path(value):
    return isinstance(value, (str, os.PathLike))


class Inputs:
    """The in-memory inputs of one call, alive until the call returns."""

    def __init__(self):
        self._held = []

    def text(self, name, text):
        held = _native.MemoryInput(name, text)
        self._held.append(held)
        return held.path

    def table(self, value, name):
        """A path for a table: a file path as is, else the table's CSV text
        held in memory under `name`. Returns (path, DataFrame or None)."""
        if is_path(value):
            return os.fspath(value), None
        frame = to_frame(value, name)
        return self.text(name, frame_to_csv(frame)), frame

    def parameters(self, value, name="parameters"):
        """A path for a parameter file: a path as is, a FitResult or a dict
        (the parameter file's JSON) held in memory."""
        if is_path(value):
            return os.fspath(value)
        json_text = getattr(value, "json_text", None)
        if json_text is not None:
            return self.text(name, json_text)
        if isinstance(value, dict):
            return self.text(name, json.dumps(value, indent=2) + "\n")
        raise InputError(
            f"{name}: expected a FitResult, a dict (a parameter file) or a "
            f"path, not {type(value).__name__}", "invalid_argument")


def read_csv_text(text):
    """A CSV text of the library as a DataFrame, floats read exactly."""
    return pd.read_csv(io.StringIO(text), float_precision="round_trip",
                       keep_default_na=False, na_values=[""])


def read_exact_csv_text(text):
    """The same, except that a column whose numbers a double cannot hold
    exactly (a 19-digit timestamp) stays text: fitting the DataFrame then
    reads the same decimals as fitting the file."""
    from decimal import Decimal, InvalidOperation
    frame = read_csv_text(text)
    floats = [c for c in frame.columns
              if pd.api.types.is_float_dtype(frame[c].dtype)]
    if not floats:
        return frame
    texts = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False,
                        usecols=floats)
    for c in floats:
        exact = True
        for cell, value in zip(texts[c].tolist(), frame[c].tolist()):
            if cell == "" or value != value:
                continue
            try:
                if Decimal(cell) != Decimal(repr(value)):
                    exact = False
                    break
            except InvalidOperation:
                exact = False
                break
        if not exact:
            frame[c] = texts[c]
    return frame


def read_csv_file(path):
    """A CSV file's rows, blank lines kept (as rows of NaN), so that row
    position + 2 is the file's line, as the library numbers them."""
    return pd.read_csv(path, float_precision="round_trip",
                       keep_default_na=False, na_values=[""],
                       skip_blank_lines=False)
