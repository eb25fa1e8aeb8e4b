"""A self-contained HTML report of a macrocal fit, with matplotlib figures.

The core, :func:`render_html`, takes the pieces as plain data -- the parameter
file (a dict), the observations and the applied calibration (DataFrames), the
fault report and the comparison of methods (the JSON of ``macrocal faults
--format json`` and ``macrocal compare --format json``) -- and returns one
HTML string with every figure embedded as an SVG data URI: no external file,
no network, no JavaScript. :func:`make_figures` returns the same figures as
matplotlib Figures (Agg, no pyplot state), for notebooks and for the PNG
figures of the docs.

:func:`report` and the command line (``python3 -m macrocal.report --params
p.json DATA.csv -o report.html``) gather the pieces with the package
(``macrocal.apply``, ``macrocal.faults``, ``macrocal.compare``) and write
the file atomically. The output is byte-identical run to run.
"""

import argparse
import base64
import decimal
import html
import io
import json
import math
import os
import re
import sys
import tempfile

import numpy as np
import pandas as pd
import matplotlib
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure  # no pyplot: no global state, no GUI backend

__all__ = [
    "ReportFigure",
    "make_figures",
    "render_html",
    "report",
    "main",
    "figure_truth",
    "figure_residual_histograms",
    "figure_estimates",
    "figure_network",
]

# Fixed so that the SVG ids and the files are the same on every run.
_RC = {
    "svg.hashsalt": "macrocal-report",
    "svg.fonttype": "path",
    "font.family": "DejaVu Sans",
    "font.size": 9.0,
    "axes.titlesize": 9.0,
    "axes.labelsize": 9.0,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "legend.fontsize": 8.0,
    "figure.dpi": 100.0,
    "path.simplify": True,
}
_SVG_METADATA = {"Date": None, "Creator": None, "Format": None, "Type": None}
_PNG_METADATA = {"Software": None}

_BEFORE = "#9b9b9b"
_AFTER = "#1f6fb4"
_FLAG = "#c8102e"
_MAX_DEVICE_PANELS = 36
_MAX_LABELLED_DEVICES = 60
_MAX_POINTS = 4000  # per scatter panel; beyond, every k-th row is drawn
_MAX_MDS_DEVICES = 1500


class ReportError(Exception):
    """Bad input to the report: the message names the file and what is wrong."""


class ReportFigure:
    """One figure of the report: a matplotlib Figure, or the reason it is absent."""

    def __init__(self, key, title, caption, figure=None, reason=None):
        self.key = key
        self.title = title
        self.caption = caption
        self.figure = figure
        self.reason = reason

    def __repr__(self):
        state = "figure" if self.figure is not None else "skipped: " + str(self.reason)
        return "ReportFigure(%r, %s)" % (self.key, state)


# --------------------------------------------------------------------------
# Reading the pieces


def _natural_key(text):
    """n2 before n10: digit runs compare as numbers."""
    parts = re.split(r"(\d+)", str(text))
    return [(0, int(p), "") if p.isdigit() else (1, 0, p) for p in parts]


def _fmt(x, digits=4):
    """A number as short text, the same on every run; '' for None."""
    if x is None:
        return ""
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return str(v)
    return format(v, ".%dg" % digits)


def _numeric(series):
    return pd.to_numeric(series, errors="coerce").astype(float)


def _decimal(text):
    try:
        d = decimal.Decimal(str(text).strip())
    except (decimal.InvalidOperation, ValueError):
        return None
    return d if d.is_finite() else None


def _difference(a, b):
    """a - b row by row as doubles, formed exactly from the text of the readings
    (clock times of 13 digits keep their nanoseconds); NaN where either is not a
    number."""
    if a.dtype != object and b.dtype != object:
        return (_numeric(a) - _numeric(b)).to_numpy()
    out = np.full(len(a), np.nan)
    with decimal.localcontext() as ctx:
        ctx.prec = 60
        for i, (x, y) in enumerate(zip(a.tolist(), b.tolist())):
            dx, dy = _decimal(x), _decimal(y)
            if dx is not None and dy is not None:
                out[i] = float(dx - dy)
    return out


class _Pieces:
    """The inputs, checked, with the columns the figures need found."""

    def __init__(self, params, observations, calibrated, faults, positions):
        if not isinstance(params, dict) or "devices" not in params or "model" not in params:
            raise ReportError(
                "the parameter file is not a macrocal parameter file "
                "(it needs 'model' and 'devices'; write one with macrocal fit -o)")
        self.params = params
        model = params.get("model") or {}
        self.model = str(model.get("name", "?"))
        self.kind = str(model.get("observations", "pairs"))
        self.options = model.get("options") or {}
        fit = params.get("fit") or {}
        self.fit = fit
        self.unit = str(fit.get("residual_unit") or self.options.get("unit") or "")
        self.method = str(params.get("method", "?"))
        self.devices = [str(d.get("id")) for d in params["devices"]]
        self.device_set = set(self.devices)
        self.components = {str(d.get("id")): int(d.get("component", 0))
                           for d in params["devices"]}
        # Parameter names in the file's order, with their units and roles.
        self.parameters = [p for p in (params.get("parameters") or []) if "name" in p]
        if not self.parameters:
            names = []
            for d in params["devices"]:
                for name in d.get("parameters", {}):
                    if name not in names:
                        names.append(name)
            self.parameters = [{"name": n} for n in names]
        self.faults = faults
        self.positions = positions

        table = calibrated if calibrated is not None else observations
        self.has_calibrated = calibrated is not None and "calibrated" in calibrated.columns
        if calibrated is not None and "calibrated" not in calibrated.columns:
            raise ReportError(
                "the applied calibration has no column 'calibrated' "
                "(it is the output of macrocal apply)")
        if table is None:
            raise ReportError("no observations given")
        self.table = table.reset_index(drop=True)
        self.device_columns = self._device_columns()
        for c in self.device_columns:
            if len(self.table) and not self.table[c].astype(str).isin(self.device_set).any():
                raise ReportError(
                    "no device of column '%s' (%s, ...) is in the parameter file: is it the "
                    "parameter file of these observations?" % (
                        c, ", ".join(self.table[c].astype(str).head(3))))
        self.event_column = "event" if "event" in self.table.columns else None
        if self.kind == "events" and self.event_column is None:
            raise ReportError("the observations of an event model need a column 'event'")
        self.reading_column = self._reading_column()
        self.reading = (_numeric(self.table[self.reading_column])
                        if self.reading_column else None)
        self.truth = _numeric(self.table["truth"]) if "truth" in self.table.columns else None
        self.calibrated = (_numeric(self.table["calibrated"]) if self.has_calibrated
                           else None)
        self.weight = (_numeric(self.table["weight"]) if "weight" in self.table.columns
                       else pd.Series(np.ones(len(self.table)), index=self.table.index))
        self.residual, self.residual_source = self._residuals()
        self.flagged = {}
        for f in (faults or {}).get("flagged_devices", []) or []:
            self.flagged.setdefault(str(f.get("id")), []).append(f)

    def _device_columns(self):
        """The columns that name devices: roles first, else columns of device ids."""
        columns = list(self.table.columns)
        found = []
        for p in self.parameters:
            role = p.get("role")
            if role in columns and role not in found and role != "event":
                found.append(role)
        if self.kind == "pairs" and len(found) >= 2:
            return found[:2]
        if self.kind == "events" and found:
            return found[:1]
        found = []
        skip = {"event", "truth", "calibrated", "weight", "residual", "measured", "value",
                "time"}
        for c in columns:
            if c in skip:
                continue
            values = self.table[c].astype(str)
            if len(values) and values.isin(self.device_set).all():
                found.append(c)
        need = 2 if self.kind == "pairs" else 1
        if len(found) < need:
            raise ReportError(
                "cannot tell which column names the devices: no column's values are all "
                "devices of the parameter file (is it the parameter file of these "
                "observations?)")
        return found[:need]

    def _reading_column(self):
        columns = set(self.table.columns)
        candidates = []
        for key in ("value_column", "time_column", "column"):
            v = self.options.get(key)
            if isinstance(v, str):
                candidates.append(v)
        candidates += ["measured", "value", "time", "rss", "reading"]
        for c in candidates:
            if c in columns:
                return c
        return None

    def _residuals(self):
        """Per row: calibrated minus truth (pairs), minus the event's mean (events)."""
        if self.calibrated is None:
            return None, "no applied calibration given"
        if self.kind == "pairs":
            if self.truth is None:
                return None, "the observations have no column 'truth'"
            return (self.calibrated - self.truth,
                    "calibrated value minus truth (the fit's residual)")
        events = self.table[self.event_column].astype(str)
        # Relative to each event's first calibrated reading, exactly: the
        # readings may be clock times far beyond a double's 16 digits.
        raw = self.table["calibrated"]
        first = raw.groupby(events).transform("first")
        rel = pd.Series(_difference(raw, first), index=self.table.index)
        ok = rel.notna() & self.weight.notna()
        w = self.weight.where(ok, 0.0)
        sum_w = w.groupby(events).transform("sum")
        sum_cw = (rel.where(ok, 0.0) * w).groupby(events).transform("sum")
        count = ok.astype(int).groupby(events).transform("sum")
        residual = (rel - sum_cw / sum_w).where(ok & (count >= 2))
        return residual, ("calibrated reading minus the weighted mean of its event's "
                          "calibrated readings (the fit's residual)")

    def rows_of(self, device):
        """A boolean array: the rows where device takes part, in any role."""
        if not hasattr(self, "_device_arrays"):
            self._device_arrays = [self.table[c].astype(str).to_numpy()
                                   for c in self.device_columns]
        mask = np.zeros(len(self.table), dtype=bool)
        for a in self._device_arrays:
            mask |= a == device
        return mask


# --------------------------------------------------------------------------
# Figures


def _new_figure(width, height):
    fig = Figure(figsize=(width, height))
    return fig


def _without_line_per_component(x, y, component):
    """y less its least-squares line in x, fitted per component."""
    out = np.array(y, dtype=float)
    for c in sorted(set(component.tolist())):
        m = component == c
        if m.sum() >= 2 and np.ptp(x[m]) > 0:
            xc = x[m] - x[m].mean()
            slope = float(np.dot(xc, y[m] - y[m].mean()) / np.dot(xc, xc))
            out[m] = y[m] - y[m].mean() - slope * xc
        elif m.any():
            out[m] = y[m] - y[m].mean()
    return out


def figure_truth(pieces):
    """Paper figs. 4-8: estimate against truth, before and after calibration."""
    p = pieces
    title = "Estimated against true value, before and after calibration"
    if p.truth is None:
        return ReportFigure("truth", title, "", reason=(
            "the observations have no column 'truth' (the known answer), so there is "
            "nothing to compare the estimates with"))
    if p.reading is None:
        return ReportFigure("truth", title, "", reason="no reading column found")
    if p.calibrated is None:
        return ReportFigure("truth", title, "", reason="no applied calibration given")
    truth = p.truth.to_numpy()
    before = p.reading.to_numpy()
    after = p.calibrated.to_numpy()
    ok = np.isfinite(truth) & np.isfinite(before) & np.isfinite(after)
    if p.kind != "pairs":
        # Errors and times formed exactly from the text, before any rounding.
        t = p.table
        before_error = _difference(t[p.reading_column], t["truth"])[ok]
        after_error = _difference(t["calibrated"], t["truth"])[ok]
        lowest = t["truth"][ok].iloc[int(np.argmin(truth[ok]))] if ok.any() else 0.0
        x = _difference(t["truth"], pd.Series([lowest] * len(t), index=t.index,
                                              dtype=t["truth"].dtype))[ok]
    truth, before, after = truth[ok], before[ok], after[ok]
    stride = int(math.ceil(len(truth) / _MAX_POINTS)) if len(truth) > _MAX_POINTS else 1
    sample = "" if stride == 1 else (
        " Of %d rows every %d-th is drawn; the RMS errors are over all." % (len(truth), stride))
    unit = " [%s]" % p.unit if p.unit else ""
    fig = _new_figure(8.0, 3.8)
    axes = fig.subplots(1, 2, sharex=True, sharey=(p.kind == "pairs"))
    if p.kind == "pairs":
        caption = (
            "Every observation's estimate against the true value (after the paper's "
            "figs. 4-8). Left: the raw readings; right: after calibration. On the "
            "diagonal the estimate is exact; the spread about it is what calibration "
            "removes.")
        lo = float(min(truth.min(), before.min(), after.min()))
        hi = float(max(truth.max(), before.max(), after.max()))
        for ax, y, name, colour in ((axes[0], before, "before calibration", _BEFORE),
                                    (axes[1], after, "after calibration", _AFTER)):
            ax.plot([lo, hi], [lo, hi], color="black", lw=0.8, zorder=1)
            ax.scatter(truth[::stride], y[::stride], s=6, color=colour, alpha=0.6, lw=0,
                       zorder=2)
            err = y - truth
            ax.set_title("%s: RMS error %s%s" % (name, _fmt(np.sqrt(np.mean(err ** 2)), 3),
                                                 " " + p.unit if p.unit else ""))
            ax.set_xlabel("true value" + unit)
            ax.grid(True, lw=0.3, alpha=0.5)
        axes[0].set_ylabel("estimate" + unit)
    else:
        caption = (
            "Every reading's error (reading minus the true stimulus) against the true "
            "stimulus, the analogue of the paper's figs. 4-8 for devices that read a "
            "shared event. Left: raw readings; right: calibrated. A relative "
            "calibration makes the devices agree but cannot see what they all share "
            "(the gauge: the average device's error), so in both panels one straight "
            "line in the truth per connected component is taken out first (fitted by "
            "least squares), as compare does for its errors against the truth; what "
            "remains is the devices' disagreement.")
        base = float(np.min(truth)) if len(truth) else 0.0
        component = p.table[p.device_columns[0]].astype(str).map(p.components)
        component = component.fillna(-1).to_numpy()[ok]
        for ax, y, name, colour in ((axes[0], before_error, "before calibration", _BEFORE),
                                    (axes[1], after_error, "after calibration", _AFTER)):
            y = _without_line_per_component(x, y, component)
            ax.axhline(0.0, color="black", lw=0.8, zorder=1)
            ax.scatter(x[::stride], y[::stride], s=6, color=colour, alpha=0.6, lw=0, zorder=2)
            ax.set_title("%s: RMS error %s%s" % (
                name, _fmt(np.sqrt(np.mean(y ** 2)) if len(y) else 0.0, 3),
                " " + p.unit if p.unit else ""))
            ax.set_xlabel("true stimulus" + (" - %s" % _fmt(base, 12) if base else "") + unit)
            ax.grid(True, lw=0.3, alpha=0.5)
        axes[0].set_ylabel("reading - truth, less a line per component" + unit)
    fig.tight_layout()
    return ReportFigure("truth", title, caption + sample, figure=fig)


def _device_residuals(p):
    res = p.residual.to_numpy()
    out = {}
    for d in p.devices:
        r = res[p.rows_of(d)]
        out[d] = r[np.isfinite(r)]
    return out


def figure_residual_histograms(pieces):
    """Residuals: one histogram overall and one small panel per device."""
    p = pieces
    title = "Residuals, overall and per device"
    if p.residual is None:
        return ReportFigure("residuals", title, "", reason=(
            "no residuals: " + p.residual_source))
    r = p.residual.to_numpy()
    r = r[np.isfinite(r)]
    if len(r) == 0:
        return ReportFigure("residuals", title, "", reason="no finite residual")
    per_device = _device_residuals(p)
    order = sorted(p.devices, key=_natural_key)
    shown = order
    note = ""
    if len(order) > _MAX_DEVICE_PANELS:
        # The flagged devices first, then those with the largest RMS residual.
        def rms(d):
            v = per_device[d]
            return float(np.sqrt(np.mean(v ** 2))) if len(v) else 0.0

        ranked = sorted(order, key=lambda d: (0 if d in p.flagged else 1, -rms(d),
                                              _natural_key(d)))
        shown = sorted(ranked[:_MAX_DEVICE_PANELS], key=_natural_key)
        note = (" Of %d devices the %d shown are the flagged ones and those with the "
                "largest RMS residual." % (len(order), len(shown)))
    lim = float(np.quantile(np.abs(r), 0.995)) if len(r) else 1.0
    lim = max(lim, float(np.max(np.abs(r))) if len(r) < 200 else lim)
    if not (lim > 0):
        lim = 1.0
    bins = np.linspace(-lim, lim, 41)
    ncols = 6
    nrows = int(math.ceil(len(shown) / ncols))
    height = 2.4 + 1.0 * nrows
    fig = _new_figure(8.0, height)
    grid = fig.add_gridspec(1 + nrows, ncols, height_ratios=[2.4] + [1.0] * nrows)
    ax = fig.add_subplot(grid[0, :])
    ax.hist(np.clip(r, -lim, lim), bins=bins, color=_AFTER, alpha=0.8)
    unit = " [%s]" % p.unit if p.unit else ""
    sd = float(np.std(r))
    ax.set_title("all %d residuals: RMS %s, sd %s%s" % (
        len(r), _fmt(np.sqrt(np.mean(r ** 2)), 3), _fmt(sd, 3),
        " " + p.unit if p.unit else ""))
    ax.set_xlabel("residual" + unit)
    ax.set_ylabel("count")
    if sd > 0:
        xs = np.linspace(-lim, lim, 201)
        width = bins[1] - bins[0]
        ax.plot(xs, len(r) * width * np.exp(-0.5 * (xs / sd) ** 2) / (sd * math.sqrt(2 * math.pi)),
                color="black", lw=0.8, label="normal, same sd")
        ax.legend(loc="upper right", frameon=False)
    ax.set_xlim(-lim, lim)
    for i, d in enumerate(shown):
        a = fig.add_subplot(grid[1 + i // ncols, i % ncols])
        v = per_device[d]
        colour = _FLAG if d in p.flagged else _AFTER
        a.hist(np.clip(v, -lim, lim), bins=bins[::2], color=colour, alpha=0.85)
        a.set_xlim(-lim, lim)
        a.set_title(d + (" (flagged)" if d in p.flagged else ""), fontsize=7,
                    color=colour if d in p.flagged else "black", pad=2)
        a.tick_params(labelsize=6, length=2, pad=1)
        a.set_yticks([])
    fig.subplots_adjust(left=0.06, right=0.98, top=1 - 0.3 / height,
                        bottom=0.25 / height, hspace=0.75, wspace=0.08)
    caption = (
        "Residual: " + p.residual_source + ". The top panel holds every residual (beyond "
        "the 99.5th percentile of |residual| clipped to the edge bins); below, one panel "
        "per device on the same scale (a device's rows in any role), flagged devices "
        "in red. A wide or off-centre device is the one to look at." + note)
    return ReportFigure("residuals", title, caption, figure=fig)


def figure_estimates(pieces):
    """Per-device estimates with +-sigma bars, one panel per parameter."""
    p = pieces
    title = "Per-device estimates with \u00b1\u03c3"
    order = sorted(p.devices, key=lambda d: (p.components.get(d, 0), _natural_key(d)))
    by_id = {str(d.get("id")): d for d in p.params["devices"]}
    names = [q["name"] for q in p.parameters]
    names = [n for n in names
             if any(n in (by_id[d].get("parameters") or {}) for d in order)]
    if not names or not order:
        return ReportFigure("estimates", title, "", reason="the parameter file holds no estimate")
    n = len(order)
    width = min(12.0, max(6.0, 0.16 * n + 1.5))
    fig = _new_figure(width, 0.5 + 1.9 * len(names))
    axes = fig.subplots(len(names), 1, sharex=True, squeeze=False)[:, 0]
    x = np.arange(n)
    comps = [p.components.get(d, 0) for d in order]
    boundaries = [i - 0.5 for i in range(1, n) if comps[i] != comps[i - 1]]
    for ax, name in zip(axes, names):
        unit = ""
        vals, sig, est = [], [], []
        for d in order:
            q = (by_id[d].get("parameters") or {}).get(name) or {}
            v = q.get("value")
            s = q.get("sigma")
            unit = unit or str(q.get("unit") or "")
            vals.append(float(v) if isinstance(v, (int, float)) else np.nan)
            sig.append(float(s) if isinstance(s, (int, float)) else np.nan)
            est.append(q.get("status") == "estimated")
        vals, sig, est = np.array(vals), np.array(sig), np.array(est, dtype=bool)
        has_sigma = est & np.isfinite(sig)
        colours = [_FLAG if d in p.flagged else _AFTER for d in order]
        ax.errorbar(x[has_sigma], vals[has_sigma], yerr=sig[has_sigma], fmt="none",
                    ecolor="#555555", elinewidth=0.8, capsize=1.5, zorder=2)
        ax.scatter(x[est], vals[est], s=12, c=[c for c, e in zip(colours, est) if e],
                   zorder=3, lw=0)
        other = ~est & np.isfinite(vals)
        if other.any():
            ax.scatter(x[other], vals[other], s=14, facecolors="none",
                       edgecolors="#555555", zorder=3, lw=0.8,
                       label="not estimated (fixed, held or unidentified)")
            ax.legend(loc="best", frameon=False)
        ax.set_ylabel(name + (" [%s]" % unit if unit and unit != "1" else ""))
        ax.grid(True, axis="y", lw=0.3, alpha=0.5)
        for b in boundaries:
            ax.axvline(b, color="#555555", lw=0.8, ls=":")
    last = axes[-1]
    last.set_xlim(-0.7, n - 0.3)
    if n <= _MAX_LABELLED_DEVICES * 2:
        last.set_xticks(x)
        last.set_xticklabels(order, rotation=90 if n > 12 else 0, fontsize=6 if n > 40 else 7)
    last.set_xlabel("device")
    fig.tight_layout(pad=0.4, h_pad=0.4)
    caption = (
        "Every device's estimate of each parameter with a bar of one standard error "
        "(%s), in the gauge of the fit (%s); flagged devices in red, hollow markers "
        "for values that were not estimated. Estimates are relative to the gauge: "
        "compare devices within one component only (devices are ordered by connected "
        "component, dotted lines between components)." % (
            (p.fit.get("uncertainty") or {}).get("scale", "as in the parameter file"),
            (p.params.get("gauge") or {}).get("policy", "?")))
    return ReportFigure("estimates", title, caption, figure=fig)


def _edges(p):
    """Undirected device pairs with a count of the observations that join them."""
    counts = {}
    t = p.table
    if p.kind == "pairs":
        a = t[p.device_columns[0]].astype(str).to_numpy()
        b = t[p.device_columns[1]].astype(str).to_numpy()
        truth = p.truth.to_numpy() if p.truth is not None else None
        for i in range(len(a)):
            if a[i] == b[i]:
                continue
            key = (a[i], b[i]) if _natural_key(a[i]) <= _natural_key(b[i]) else (b[i], a[i])
            c = counts.setdefault(key, [0, 0.0, 0])
            c[0] += 1
            if truth is not None and np.isfinite(truth[i]):
                c[1] += float(truth[i])
                c[2] += 1
    else:
        col = p.device_columns[0]
        groups = t.groupby(t[p.event_column].astype(str), sort=True)[col]
        for _, devs in groups:
            ds = sorted(set(devs.astype(str)), key=_natural_key)
            for i in range(len(ds)):
                for j in range(i + 1, len(ds)):
                    c = counts.setdefault((ds[i], ds[j]), [0, 0.0, 0])
                    c[0] += 1
    return counts


def _connected(devices, edges):
    parent = {d: d for d in devices}

    def find(d):
        while parent[d] != d:
            parent[d] = parent[parent[d]]
            d = parent[d]
        return d

    for a, b in edges:
        if a in parent and b in parent:
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[max(ra, rb, key=_natural_key)] = min(ra, rb, key=_natural_key)
    return len({find(d) for d in devices}) == 1


def _layout(p, order, edges):
    """Positions: given, else classical MDS of the truth distances, else a circle."""
    if p.positions is not None:
        pos = p.positions
        cols = list(pos.columns)
        if "device" in cols and "x" in cols and "y" in cols:
            xy = {str(r["device"]): (float(r["x"]), float(r["y"]))
                  for _, r in pos.iterrows()}
            if all(d in xy for d in order):
                return np.array([xy[d] for d in order]), "the given positions"
    n = len(order)
    if (p.kind == "pairs" and p.truth is not None and 3 <= n <= _MAX_MDS_DEVICES
            and _connected(order, edges)):
        index = {d: i for i, d in enumerate(order)}
        dist = np.full((n, n), np.inf)
        np.fill_diagonal(dist, 0.0)
        for (a, b), (_, total, k) in edges.items():
            if k and a in index and b in index:
                dist[index[a], index[b]] = dist[index[b], index[a]] = total / k
        # Shortest paths fill the pairs that were not observed.
        for k in range(n):
            dist = np.minimum(dist, dist[:, k:k + 1] + dist[k:k + 1, :])
        if np.all(np.isfinite(dist)):
            j = np.eye(n) - np.ones((n, n)) / n
            b = -0.5 * j @ (dist ** 2) @ j
            w, v = np.linalg.eigh(b)
            top = np.argsort(-w)[:2]
            if np.all(w[top] > 0):
                xy = v[:, top] * np.sqrt(w[top])
                for c in range(2):  # a fixed sign: the largest entry positive
                    if xy[np.argmax(np.abs(xy[:, c])), c] < 0:
                        xy[:, c] = -xy[:, c]
                return xy, "classical MDS of the true distances"
    angles = 2 * math.pi * np.arange(n) / max(n, 1)
    return (np.column_stack([np.cos(angles), np.sin(angles)]),
            "a circle in device order (no positions given%s)" % (
                "" if p.kind == "events" else ", or the truth cannot place them"))


def figure_network(pieces):
    """The network graph: devices, observed pairs, flagged devices marked."""
    p = pieces
    title = "The network"
    order = sorted(p.devices, key=_natural_key)
    if not order:
        return ReportFigure("network", title, "", reason="no device")
    edges = _edges(p)
    xy, how = _layout(p, order, edges)
    index = {d: i for i, d in enumerate(order)}
    flagged_pairs = set()
    for f in (p.faults or {}).get("flagged_observations", []) or []:
        ds = [str(d) for d in f.get("devices", [])]
        if len(ds) == 2:
            flagged_pairs.add(tuple(sorted(ds, key=_natural_key)))
    sx, sy = float(np.ptp(xy[:, 0])), float(np.ptp(xy[:, 1]))
    aspect = sy / sx if sx > 0 and sy > 0 else 1.0
    fig = _new_figure(7.0, min(8.0, max(3.0, 6.2 * aspect + 1.0)))
    ax = fig.add_subplot(1, 1, 1)
    segments, flagged_segments = [], []
    max_count = max([c[0] for c in edges.values()] or [1])
    widths = []
    for (a, b), c in sorted(edges.items(), key=lambda kv: (_natural_key(kv[0][0]),
                                                           _natural_key(kv[0][1]))):
        if a not in index or b not in index:
            continue
        seg = [xy[index[a]], xy[index[b]]]
        if (a, b) in flagged_pairs:
            flagged_segments.append(seg)
        else:
            segments.append(seg)
            widths.append(0.3 + 1.2 * c[0] / max_count)
    if segments:
        ax.add_collection(LineCollection(segments, colors="#8aa9c8", linewidths=widths,
                                         alpha=0.45, zorder=1))
    if flagged_segments:
        ax.add_collection(LineCollection(flagged_segments, colors=_FLAG, linewidths=1.6,
                                         linestyles="dashed", zorder=2,
                                         label="flagged observation"))
    is_flagged = np.array([d in p.flagged for d in order])
    ax.scatter(xy[~is_flagged, 0], xy[~is_flagged, 1], s=40, color=_AFTER, zorder=3,
               edgecolors="white", lw=0.6, label="device")
    if is_flagged.any():
        ax.scatter(xy[is_flagged, 0], xy[is_flagged, 1], s=110, color=_FLAG, marker="X",
                   zorder=4, edgecolors="white", lw=0.6, label="flagged device")
    if len(order) <= _MAX_LABELLED_DEVICES:
        for d, (x, y) in zip(order, xy):
            text = d
            if d in p.flagged:
                text += "\n" + ", ".join(
                    "%s %s" % (f.get("role", ""), f.get("kind", "")) for f in p.flagged[d])
            ax.annotate(text, (x, y), xytext=(4, 3), textcoords="offset points",
                        fontsize=7, va="bottom", linespacing=1.0, color=_FLAG if d in p.flagged else "#333333", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.margins(0.12, 0.1)
    ax.autoscale_view()
    ax.set_xticks([])
    ax.set_yticks([])
    for s in ax.spines.values():
        s.set_visible(False)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), frameon=False, ncol=3)
    fig.tight_layout(pad=0.3)
    what = ("an edge joins two devices that observed each other (width: how many "
            "observations)" if p.kind == "pairs" else
            "an edge joins two devices that read a common event (width: how many events)")
    caption = ("Devices placed by %s; %s. Devices the fault tests flagged are red "
               "crosses, labelled with the role and kind of fault; flagged single "
               "observations are red dashed edges." % (how, what))
    if p.faults is None:
        caption += " No fault report was given, so nothing is marked."
    return ReportFigure("network", title, caption, figure=fig)


def make_figures(params, observations, calibrated=None, faults=None, positions=None):
    """The report's figures, in order, each a ReportFigure (a Figure or a reason).

    params: the parameter file (dict); observations: the input rows (DataFrame);
    calibrated: the output of apply (the rows plus 'calibrated'); faults: the
    JSON of ``macrocal faults --params P --format json`` (dict); positions: an
    optional DataFrame device,x,y for the network graph.
    """
    with matplotlib.rc_context(_RC):
        pieces = _Pieces(params, observations, calibrated, faults, positions)
        return _figures(pieces)


def _figures(pieces):
    with matplotlib.rc_context(_RC):
        return [figure_truth(pieces), figure_residual_histograms(pieces),
                figure_estimates(pieces), figure_network(pieces)]


def figure_svg(figure):
    """A Figure as SVG text, the same bytes on every run."""
    with matplotlib.rc_context(_RC):
        buf = io.StringIO()
        figure.savefig(buf, format="svg", metadata=_SVG_METADATA)
        return buf.getvalue()


def figure_png(figure, path, dpi=90, colours=None):
    """Writes a Figure as PNG (no software tag, so the same bytes on every run);
    colours: reduce to a palette of that many colours (smaller files, for docs)."""
    with matplotlib.rc_context(_RC):
        if colours is None:
            figure.savefig(path, format="png", dpi=dpi, metadata=_PNG_METADATA)
            return
        from PIL import Image  # Pillow comes with Debian's matplotlib
        buf = io.BytesIO()
        figure.savefig(buf, format="png", dpi=dpi, metadata=_PNG_METADATA)
        buf.seek(0)
        with Image.open(buf) as image:
            small = image.convert("RGB").quantize(colors=int(colours), dither=Image.Dither.NONE)
            small.save(path, format="PNG", optimize=True)


# --------------------------------------------------------------------------
# HTML

_CSS = """
body{font-family:"DejaVu Sans",Arial,sans-serif;max-width:64rem;margin:1.5rem auto;
padding:0 1rem;color:#222;line-height:1.4}
h1{font-size:1.5rem;margin-bottom:.2rem}h2{font-size:1.15rem;margin-top:2rem;
border-bottom:1px solid #ccc}table{border-collapse:collapse;margin:.6rem 0;font-size:.85rem}
th,td{border:1px solid #ccc;padding:.2rem .5rem;text-align:right}
th{background:#f0f3f6}td.l,th.l{text-align:left}figure{margin:.8rem 0}
figure img{max-width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.85rem;color:#444;max-width:56rem}
.skip{color:#7a4b00;background:#fff6e0;padding:.4rem .6rem}
.flag{color:#c8102e}ul{font-size:.9rem}.small{font-size:.8rem;color:#555}
"""


def _e(text):
    return html.escape(str(text), quote=True)


def _table(header, rows, left=1):
    out = ["<table>"]
    if header:
        out.append("<tr>")
        out += ['<th class="l">%s</th>' % _e(h) if i < left else "<th>%s</th>" % _e(h)
                for i, h in enumerate(header)]
        out.append("</tr>")
    for r in rows:
        out.append("<tr>")
        out += ['<td class="l">%s</td>' % _e(v) if i < left else "<td>%s</td>" % _e(v)
                for i, v in enumerate(r)]
        out.append("</tr>")
    out.append("</table>")
    return "".join(out)


def _summary(p, params, faults):
    fit = p.fit
    rows = [
        ("program", params.get("program", "")),
        ("model", p.model + " (" + p.kind + ")"),
        ("method", p.method),
        ("devices", len(p.devices)),
        ("observations", fit.get("observations", len(p.table))),
        ("unknowns", fit.get("unknowns", "")),
        ("degrees of freedom", fit.get("degrees_of_freedom", "")),
        ("RMS residual", (_fmt(fit.get("rms_residual")) + " " + p.unit)
         if "rms_residual" in fit else ""),
        ("chi2/dof", _fmt(fit.get("reduced_chi2")) if "reduced_chi2" in fit else ""),
        ("loss", fit.get("loss", "")),
        ("gauge", (params.get("gauge") or {}).get("policy", "")),
        ("uncertainty", (fit.get("uncertainty") or {}).get("scale", "")),
    ]
    if faults:
        g = faults.get("final") or faults.get("global") or {}
        if g:
            rows.append(("fault test (global)", "chi2 %s on %s dof, p = %s: %s" % (
                _fmt(g.get("chi2")), _fmt(g.get("dof")), _fmt(g.get("p_value"), 3),
                "passed" if g.get("passed") else "failed")))
        rows.append(("flagged", "%d devices, %d observations, %d events" % (
            len(faults.get("flagged_devices") or []),
            len(faults.get("flagged_observations") or []),
            len(faults.get("flagged_events") or []))))
    return _table(None, [(k, _fmt(v) if not isinstance(v, str) else v)
                             for k, v in rows if v != ""], left=2)


def _notes(p, params, faults):
    items = []
    for n in p.fit.get("notes") or []:
        items.append(("fit", n))
    for s in p.fit.get("stages") or []:
        items.append(("stage", s))
    for c in (params.get("gauge") or {}).get("components") or []:
        dirs = "; ".join(c.get("directions") or [])
        text = "component %s (%s devices): rank %s of %s unknowns" % (
            c.get("component"), c.get("devices"), c.get("rank"), c.get("unknowns"))
        if dirs:
            text += "; gauge directions fixed: " + dirs
        if c.get("unidentified"):
            text += "; %s unidentified" % c.get("unidentified")
        items.append(("gauge", text))
    by_status = {}
    devices = sorted(params.get("devices") or [], key=lambda d: _natural_key(d.get("id")))
    for d in devices:
        for name, q in (d.get("parameters") or {}).items():
            status = q.get("status")
            if status not in (None, "estimated"):
                by_status.setdefault((str(status), name), []).append(str(d.get("id")))
    order = {q.get("name"): i for i, q in enumerate(p.parameters)}
    for (status, name) in sorted(by_status, key=lambda k: (k[0], order.get(k[1], 99), k[1])):
        ids = by_status[(status, name)]
        if len(ids) == len(devices):
            who = "every device (%d)" % len(ids)
        else:
            who = ", ".join(ids[:30]) + (", ... (%d devices)" % len(ids) if len(ids) > 30
                                         else "")
        items.append(("status " + status, "%s of %s" % (name, who)))
    for n in (faults or {}).get("notes") or []:
        items.append(("faults", n))
    for u in (faults or {}).get("untestable") or []:
        items.append(("faults", "untestable: " + (json.dumps(u, sort_keys=True)
                                                 if not isinstance(u, str) else u)))
    if not items:
        return "<p>The fit left no notes.</p>"
    return "<ul>" + "".join("<li><b>%s</b>: %s</li>" % (_e(k), _e(v)) for k, v in items) + "</ul>"


def _faults_tables(faults):
    if faults is None:
        return "<p>No fault report was given.</p>"
    out = []
    devs = faults.get("flagged_devices") or []
    if devs:
        out.append("<h3>Flagged devices</h3>")
        out.append(_table(["device", "role", "kind", "readings", "statistic", "p-value",
                           "effect"],
                          [(f.get("id"), f.get("role", ""), f.get("kind", ""),
                            _fmt(f.get("readings")), _fmt(f.get("statistic")),
                            _fmt(f.get("p_value"), 3),
                            (_fmt(f.get("effect")) + " " + str(f.get("unit", ""))).strip())
                           for f in devs], left=3))
    obs = faults.get("flagged_observations") or []
    if obs:
        out.append("<h3>Flagged observations</h3>")
        out.append(_table(["line", "devices", "residual", "standardised", "p-value"],
                          [(_fmt(f.get("line")), " ".join(str(d) for d in f.get("devices", [])),
                            _fmt(f.get("residual")), _fmt(f.get("standardised_residual")),
                            _fmt(f.get("p_value"), 3)) for f in obs], left=2))
    events = faults.get("flagged_events") or []
    if events:
        out.append("<h3>Flagged events</h3>")
        keys = sorted({k for f in events for k in f})
        out.append(_table(keys, [[_fmt(f.get(k)) if not isinstance(f.get(k), (list, dict))
                                  else json.dumps(f.get(k), sort_keys=True) for k in keys]
                                 for f in events]))
    if not out:
        return "<p>The fault tests flagged no device, observation or event.</p>"
    return "".join(out)


_METRICS = [("avg_rel_error", "avg rel err"), ("rmse", "RMSE"),
            ("median_abs_error", "median |err|"), ("max_abs_error", "max |err|"),
            ("coverage", "coverage")]
_SETS = [("train", "fitted"), ("heldout", "held out"), ("truth_train", "vs truth, fitted"),
         ("truth_heldout", "vs truth, held out")]


def _comparison_table(comparison):
    if comparison is None:
        return "<p>No comparison of methods (the report was made without it).</p>"
    if isinstance(comparison, pd.DataFrame):
        df = comparison
        header = [str(c) for c in df.columns]
        rows = [[_fmt(v) for v in r] for r in df.itertuples(index=False, name=None)]
        return _table(header, rows)
    methods = comparison.get("methods") or {}
    if not methods:
        return "<p>The comparison holds no method.</p>"
    sets = [s for s in _SETS if any(s[0] in m for m in methods.values())]
    metrics = {}
    for key, _ in sets:
        ms = []
        for mk, name in _METRICS:
            values = [(m.get(key) or {}).get(mk) for m in methods.values()]
            if any(v is not None for v in values):
                ms.append((mk, name))
        metrics[key] = ms
    head1 = ['<th class="l"></th>'] + ['<th colspan="%d">%s</th>' % (len(metrics[k]), _e(n))
                                       for k, n in sets if metrics[k]]
    head2 = ['<th class="l">method</th>']
    for k, _ in sets:
        head2 += ["<th>%s</th>" % _e(n) for _, n in metrics[k]]
    body = []
    for name, m in methods.items():
        cells = ['<td class="l">%s</td>' % _e(name)]
        for k, _ in sets:
            part = m.get(k) or {}
            for mk, _ in metrics[k]:
                v = part.get(mk)
                if v is None:
                    text = ""
                elif mk in ("avg_rel_error", "coverage"):
                    text = _fmt(100.0 * float(v), 3) + " %"
                else:
                    text = _fmt(v)
                cells.append("<td>%s</td>" % _e(text))
        body.append("<tr>" + "".join(cells) + "</tr>")
    failed = [(n, m.get("failed_folds")) for n, m in methods.items() if m.get("failed_folds")]
    out = ["<table><tr>" + "".join(head1) + "</tr><tr>" + "".join(head2) + "</tr>"
           + "".join(body) + "</table>"]
    desc = []
    if comparison.get("error"):
        desc.append("error: " + str(comparison["error"]))
    if comparison.get("unit"):
        desc.append("unit " + str(comparison["unit"]))
    if comparison.get("folds") is not None:
        desc.append("held out: %s-fold cross-validation%s (seed %s)" % (
            comparison.get("folds"), ", blocked" if comparison.get("blocked") else "",
            comparison.get("seed")))
    for n, k in failed:
        desc.append("%s: %s folds failed" % (n, k))
    if desc:
        out.append('<p class="small">%s.</p>' % _e("; ".join(desc)))
    return "".join(out)


def render_html(params, observations, calibrated=None, faults=None, comparison=None,
                positions=None, title=None):
    """The report as one self-contained HTML string (figures as SVG data URIs).

    The same inputs give the same bytes. See make_figures for the arguments;
    comparison is the JSON of ``macrocal compare --format json`` (dict) or
    the DataFrame of ``macrocal.compare``, or None to leave the table out.
    """
    p = _Pieces(params, observations, calibrated, faults, positions)
    figures = _figures(p)
    heading = title or "macrocal report: %s, %s" % (p.model, p.method)
    out = ["<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">",
           "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">",
           "<title>%s</title><style>%s</style></head><body>" % (_e(heading), _CSS),
           "<h1>%s</h1>" % _e(heading), _summary(p, params, faults)]
    for number, f in enumerate(figures, 1):
        out.append('<h2 id="%s">%d. %s</h2>' % (_e(f.key), number, _e(f.title)))
        if f.figure is None:
            out.append('<p class="skip">Not shown: %s.</p>' % _e(f.reason))
            continue
        svg = figure_svg(f.figure)
        uri = "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")
        out.append('<figure><img id="fig-%s" src="%s" alt="%s"><figcaption>%s</figcaption>'
                   "</figure>" % (_e(f.key), uri, _e(f.title), _e(f.caption)))
    out.append('<h2 id="notes">%d. Notes and warnings</h2>' % (len(figures) + 1))
    out.append(_notes(p, params, faults))
    out.append(_faults_tables(faults))
    out.append('<h2 id="comparison">%d. Comparison of methods</h2>' % (len(figures) + 2))
    out.append(_comparison_table(comparison))
    out.append("<footer><p>%s</p></footer>" % _e(_written_by(params)))
    out.append("</body></html>\n")
    return "".join(out)


def _written_by(params):
    """Which program wrote the report and the parameter file it shows."""
    try:
        from . import macrocal_native
        version = macrocal_native.__version__
    except ImportError:  # the pure functions without the native module
        version = None
    fitted = str(params.get("program", "macrocal"))  # e.g. "macrocal 0.1.0"
    if version is None:
        return "Report of a parameter file written by %s." % fitted
    return "Written by macrocal %s, from a parameter file written by %s." % (version, fitted)


# --------------------------------------------------------------------------
# Gathering the pieces with the package, and the command line


def _read_params(path):
    try:
        with open(path, "r", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise ReportError("%s: cannot read: %s" % (path, e.strerror or e)) from None
    try:
        params = json.loads(text)
    except json.JSONDecodeError as e:
        raise ReportError("%s:%d:%d: not JSON: %s" % (path, e.lineno, e.colno, e.msg)) from None
    if not isinstance(params, dict) or params.get("format") not in (None, "macrocal-parameters"):
        raise ReportError("%s: not a macrocal parameter file" % path)
    if "devices" not in params or "model" not in params:
        raise ReportError("%s: not a macrocal parameter file (no 'model' or 'devices')" % path)
    return params


def _read_csv(path):
    try:
        return pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise ReportError("%s: cannot read as CSV: %s" % (path, e)) from None


def _same_file(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def write_atomically(path, text):
    """Writes text to path through a temporary file in its folder and a rename."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".report-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _json_of(result):
    if isinstance(result, pd.DataFrame) and isinstance(result.attrs.get("json"), dict):
        return result.attrs["json"]  # macrocal.compare: the whole JSON
    if result is None or isinstance(result, (dict, pd.DataFrame)):
        return result
    j = getattr(result, "json", None)
    return j() if callable(j) else j


def _accepted(function, kwargs):
    """The keyword arguments function takes (all of them if it takes **kwargs)."""
    import inspect
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return kwargs
    if any(q.kind == q.VAR_KEYWORD for q in parameters):
        return kwargs
    names = {q.name for q in parameters}
    return {k: v for k, v in kwargs.items() if k in names}


def gather(params_path, data, compare=True, positions=None, folds=5):
    """The pieces of a report from the package: params, observations, applied
    calibration, fault report and comparison."""
    params = _read_params(params_path)
    observations = _read_csv(data) if isinstance(data, (str, os.PathLike)) else data
    if isinstance(positions, (str, os.PathLike)):
        positions = _read_csv(positions)
    import macrocal  # the package; imported here so the pure functions need only pandas

    for name in ("apply", "faults", "compare"):
        if not callable(getattr(macrocal, name, None)):
            raise ReportError("the macrocal package has no %s(): is it built and on "
                              "PYTHONPATH?" % name)
    # The rows the fit used: the --where conditions the parameter file records.
    where = list((params.get("fit") or {}).get("where") or [])
    calibrated = macrocal.apply(params_path, data, where=where)
    faults = _json_of(macrocal.faults(data, params=params_path, where=where))
    if where:
        # The observations are the rows kept, as apply returned them.
        observations = calibrated.drop(columns=["calibrated"]).reset_index(drop=True)
    comparison = None
    if compare:
        model = params["model"]
        options = {k: v for k, v in (model.get("options") or {}).items()
                   if isinstance(v, (bool, int, float, str)) and k != "unit"}
        unit = (model.get("options") or {}).get("unit")
        kwargs = dict(options)
        kwargs["folds"] = folds
        kwargs["where"] = where
        if unit is not None:
            kwargs["unit"] = unit
        # The fit's loss and gauge, when not the defaults, for the methods compared.
        loss = (params.get("fit") or {}).get("loss")
        if loss and loss != "squared":
            kwargs["loss"] = loss
        gauge = (params.get("gauge") or {}).get("policy")
        if gauge and gauge != "sum-to-zero":
            kwargs["gauge"] = gauge
        comparison = _json_of(macrocal.compare(data, model=model["name"],
                                               **_accepted(macrocal.compare, kwargs)))
    return params, observations, calibrated, faults, comparison, positions


def report(params, data, path, compare=True, positions=None, folds=5):
    """Writes the HTML report of the fit in the parameter file params (a path)
    on data (a CSV path or DataFrame) to path, atomically; returns path."""
    inputs = [params] + [x for x in (data, positions) if isinstance(x, (str, os.PathLike))]
    for i in inputs:
        if os.path.exists(path) and _same_file(path, i):
            raise ReportError("%s: the output would overwrite an input" % path)
    pieces = gather(params, data, compare=compare, positions=positions, folds=folds)
    text = render_html(*pieces)
    write_atomically(path, text)
    return path


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="macrocal report",
        description="Write one self-contained HTML report of a fit: figures (estimates "
                    "against truth, residuals, estimates with sigma, the network), the "
                    "fit's notes and the comparison of methods.")
    parser.add_argument("data", help="the observations (CSV) the parameter file was fitted on")
    parser.add_argument("--params", required=True, help="the parameter file (macrocal fit -o)")
    parser.add_argument("-o", "--output", required=True, help="the HTML file to write")
    parser.add_argument("--no-compare", action="store_true",
                        help="leave out the comparison of methods (it refits every method)")
    parser.add_argument("--positions", help="device positions (CSV device,x,y) for the network graph")
    parser.add_argument("--folds", type=int, default=5,
                        help="folds of the comparison's held-out evaluation (0: none)")
    args = parser.parse_args(argv)
    try:
        report(args.params, args.data, args.output, compare=not args.no_compare,
               positions=args.positions, folds=args.folds)
    except ReportError as e:
        print("macrocal report: error: %s" % e, file=sys.stderr)
        return 1
    except Exception as e:  # the package's errors carry the CLI's messages
        print("macrocal report: error: %s" % e, file=sys.stderr)
        return 1
    print("macrocal report: -> %s" % args.output, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
