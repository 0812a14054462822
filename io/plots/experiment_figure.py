#!/usr/bin/env python3
"""Draws one experiment figure from a JSON spec and the CSV telemetry it names.

Usage: experiment_figure.py SPEC.json   (paths in the spec are relative to the spec's folder)

The spec (written by the C++ program) says what to draw; this script knows nothing of the experiments:

{"title": "Fig. 28: ...",                     optional, drawn as the figure's title
 "csv": "telemetry.csv",                      one header row, comma-separated numeric columns
 "png": "figure.png",                         output
 "x": {"column": "t_s", "label": "time [s]"},
 "panels": [{"ylabel": "position [mm]",       stacked vertically, sharing the x axis
             "series": [{"column": "y_m", "label": "y", "scale": 1000.0, "style": "dashed",
                         "color": "C1", "csv": "other_run.csv"}],    only "column" is required
             "band": {"low": -5.71, "high": 8.41, "label": "dead-zone"},     optional
             "shade": {"column": "in_dead_zone", "label": "pump in dead-zone"}}],  optional
 "events": [{"x": 10.0, "label": "compensation on"}],   optional, vertical lines on every panel
 "scatter": false,                            optional: one panel of series against x (v x omega)
 "band_axis": "y"}                            optional: "x" draws every band as a vertical band

style is "solid" (default), "dashed" or "dotted"; scale defaults to 1.0. A series' own "csv" is
another file with the same x column (to overlay two runs). "shade" greys the x-intervals where its
column (in the main csv) is not 0. The top-level "csv" may be left out when every series has one.
Expected errors (bad spec, missing file or column, non-numeric CSV) end with one line on stderr
and exit status 1.
"""
import csv
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

STYLES = {"solid": "-", "dashed": "--", "dotted": ":"}
BAND_COLOR = "tab:orange"  # the band is tinted so it stays distinct from the gray shade
SHADE_COLOR = "0.85"  # light gray, like the paper's gray regions

# The keys each object may hold; anything else is a typo in the spec and is reported.
TOP_KEYS = {"title", "csv", "png", "x", "panels", "events", "scatter", "band_axis"}
X_KEYS = {"column", "label"}
PANEL_KEYS = {"ylabel", "series", "band", "shade"}
SERIES_KEYS = {"column", "label", "scale", "style", "color", "csv"}
BAND_KEYS = {"low", "high", "label"}
SHADE_KEYS = {"column", "label"}
EVENT_KEYS = {"x", "label"}


class SpecError(Exception):
    """An expected problem (spec, file or column): reported as one line, without a traceback."""


# ---------------------------------------------------------------- spec checking


def check_object(value, where, allowed, required=()):
    """Checks that `value` is a JSON object with only `allowed` keys and every `required` one."""
    if not isinstance(value, dict):
        raise SpecError(f"{where} must be an object")
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise SpecError(f"unknown key {unknown[0]!r} in {where} (allowed: {', '.join(sorted(allowed))})")
    for key in required:
        if key not in value:
            raise SpecError(f"{where} has no {key!r}")
    return value


def text(obj, key, where, default=None):
    value = obj.get(key, default)
    if value is not None and not isinstance(value, str):
        raise SpecError(f"{where}.{key} must be a string")
    return value


def number(obj, key, where, default=None):
    value = obj.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where}.{key} must be a number")
    return float(value)


def check_spec(spec):
    """Validates the whole spec up front, so that nothing fails halfway through drawing."""
    check_object(spec, "the spec", TOP_KEYS, ("png", "x", "panels"))
    text(spec, "title", "spec")
    text(spec, "csv", "spec")
    text(spec, "png", "spec")
    check_object(spec["x"], "x", X_KEYS, ("column",))
    text(spec["x"], "column", "x")
    text(spec["x"], "label", "x")
    if not isinstance(spec.get("scatter", False), bool):
        raise SpecError("scatter must be true or false")
    if spec.get("band_axis", "y") not in ("x", "y"):
        raise SpecError('band_axis must be "x" or "y"')
    panels = spec["panels"]
    if not isinstance(panels, list) or not panels:
        raise SpecError("panels must be a non-empty list")
    if spec.get("scatter") and len(panels) != 1:
        raise SpecError(f"scatter: true draws exactly one panel, the spec has {len(panels)}")
    for i, panel in enumerate(panels):
        where = f"panels[{i}]"
        check_object(panel, where, PANEL_KEYS, ("series",))
        text(panel, "ylabel", where)
        if not isinstance(panel["series"], list) or not panel["series"]:
            raise SpecError(f"{where}.series must be a non-empty list")
        for j, series in enumerate(panel["series"]):
            swhere = f"{where}.series[{j}]"
            check_object(series, swhere, SERIES_KEYS, ("column",))
            for key in ("column", "label", "color", "csv"):
                text(series, key, swhere)
            number(series, "scale", swhere, 1.0)
            if series.get("style", "solid") not in STYLES:
                raise SpecError(f"{swhere}.style must be one of {', '.join(STYLES)}")
            if "csv" not in series and "csv" not in spec:
                raise SpecError(f"{swhere} has no 'csv' and the spec has no top-level 'csv'")
        if "band" in panel:
            check_object(panel["band"], f"{where}.band", BAND_KEYS, ("low", "high"))
            number(panel["band"], "low", f"{where}.band")
            number(panel["band"], "high", f"{where}.band")
            text(panel["band"], "label", f"{where}.band")
        if "shade" in panel:
            if spec.get("scatter"):
                raise SpecError(f"{where}.shade shades time intervals and cannot be used with scatter: true")
            if "csv" not in spec:
                raise SpecError(f"{where}.shade reads the top-level 'csv', which the spec does not have")
            check_object(panel["shade"], f"{where}.shade", SHADE_KEYS, ("column",))
            text(panel["shade"], "column", f"{where}.shade")
            text(panel["shade"], "label", f"{where}.shade")
    events = spec.get("events", [])
    if not isinstance(events, list):
        raise SpecError("events must be a list")
    for i, event in enumerate(events):
        check_object(event, f"events[{i}]", EVENT_KEYS, ("x",))
        number(event, "x", f"events[{i}]")
        text(event, "label", f"events[{i}]")


# ---------------------------------------------------------------- CSV reading


def load_columns(path, names):
    """Reads only the columns `names` of the CSV at `path`: {name: float array}.

    The header is read with the csv module (so a missing column can be named), the numbers with
    numpy.loadtxt, whose C reader takes well under a second for 60 000 rows x 15 columns.
    """
    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            header = next(csv.reader(f), None)
    except OSError as e:
        raise SpecError(f"cannot read CSV {path}: {e.strerror}") from None
    except (UnicodeDecodeError, csv.Error) as e:
        raise SpecError(f"cannot read CSV {path}: {e}") from None
    if not header:
        raise SpecError(f"CSV {path} is empty (no header row)")
    header = [h.strip() for h in header]
    index = {}
    for name in names:
        if name not in header:
            raise SpecError(f"column {name!r} not in {path} (columns: {', '.join(header)})")
        index[name] = header.index(name)
    usecols = sorted(set(index.values()))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # loadtxt warns on an empty file; we report it below
            data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=usecols, ndmin=2, encoding="utf-8-sig")
    except ValueError as e:
        raise SpecError(f"CSV {path} is not all numbers: {e}") from None
    if data.shape[0] == 0:
        raise SpecError(f"CSV {path} has a header but no data rows")
    return {name: data[:, usecols.index(i)] for name, i in index.items()}


def load_all(spec, base):
    """Loads every file the spec names once, with just the columns it needs from each."""
    xcol = spec["x"]["column"]
    wanted = {}  # path -> set of columns

    def want(file, column):
        wanted.setdefault(base / file, {xcol}).add(column)

    for panel in spec["panels"]:
        for series in panel["series"]:
            want(series.get("csv", spec.get("csv")), series["column"])
        if "shade" in panel:
            want(spec["csv"], panel["shade"]["column"])
    return {path: load_columns(path, sorted(cols)) for path, cols in wanted.items()}


# ---------------------------------------------------------------- drawing


def shade_intervals(ax, x, flag, label):
    """Greys the x-intervals where `flag` != 0, full panel height, as one collection.

    An interval runs from the first flagged sample to the first unflagged one after it (or the last
    sample), so even a single flagged sample shows. One PolyCollection keeps thousands of intervals
    fast, and adding it without autolim leaves the y limits to the data.
    """
    on = np.nan_to_num(flag) != 0
    step = np.diff(on.astype(np.int8))
    starts = np.flatnonzero(step == 1) + 1
    ends = np.flatnonzero(step == -1) + 1
    if on[0]:
        starts = np.r_[0, starts]
    if on[-1]:
        ends = np.r_[ends, len(on) - 1]
    verts = [[(x[s], 0), (x[s], 1), (x[e], 1), (x[e], 0)] for s, e in zip(starts, ends)]
    shade = PolyCollection(verts, transform=ax.get_xaxis_transform(), facecolor=SHADE_COLOR,
                           edgecolor="none", zorder=0, label=label)
    ax.add_collection(shade, autolim=False)


def draw_band(ax, band, axis):
    """The band: horizontal (a range of the panel's y) or, with band_axis "x", vertical."""
    span = ax.axvspan if axis == "x" else ax.axhspan
    span(band["low"], band["high"], color=BAND_COLOR, alpha=0.15, linewidth=0, zorder=0.5,
         label=band.get("label"))


def draw(spec, base):
    data = load_all(spec, base)
    xcol = spec["x"]["column"]
    panels = spec["panels"]
    scatter = spec.get("scatter", False)
    band_axis = spec.get("band_axis", "y")
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.4 * len(panels) + 1), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for ax, panel in zip(axes, panels):
        for series in panel["series"]:
            d = data[base / series.get("csv", spec.get("csv"))]
            ax.plot(d[xcol], d[series["column"]] * series.get("scale", 1.0), label=series.get("label"),
                    linestyle=STYLES[series.get("style", "solid")], color=series.get("color"),
                    linewidth=0.8 if scatter else 1.0)
        if "band" in panel:
            draw_band(ax, panel["band"], band_axis)
        if "shade" in panel:
            d = data[base / spec["csv"]]
            shade_intervals(ax, d[xcol], d[panel["shade"]["column"]], panel["shade"].get("label"))
        ax.set_ylabel(panel.get("ylabel", ""))
        ax.grid(alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        if len(handles) > 1:
            ax.legend(loc="upper right", fontsize=8)
    for i, event in enumerate(spec.get("events", [])):
        for ax in axes:
            ax.axvline(event["x"], color="0.25", linestyle="-.", linewidth=1, zorder=2.5)
        if event.get("label"):  # labelled once, at the top of the top panel
            axes[0].text(event["x"], 0.97, " " + event["label"], transform=axes[0].get_xaxis_transform(),
                         ha="left", va="top", fontsize=8, color="0.2", clip_on=True,
                         bbox=dict(facecolor="white", alpha=0.7, edgecolor="none", pad=1))
    if not scatter:  # time runs edge to edge over the data; an event outside it does not stretch the axis
        axes[0].set_xlim(min(d[xcol].min() for d in data.values()), max(d[xcol].max() for d in data.values()))
    axes[-1].set_xlabel(spec["x"].get("label", xcol))
    if spec.get("title"):
        fig.suptitle(spec["title"])
    fig.tight_layout()
    png = base / spec["png"]
    tmp = png.with_name(f"{png.name}.tmp-{os.getpid()}")  # `ehlc plot` redraws in place: never a half PNG
    try:
        with open(tmp, "wb") as f:
            fig.savefig(f, dpi=120, format="png")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, png)
    except OSError as e:
        raise SpecError(f"cannot write {png}: {e.strerror or e}") from None
    finally:
        tmp.unlink(missing_ok=True)
    return png


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    spec_path = Path(sys.argv[1])
    try:
        try:
            with open(spec_path, encoding="utf-8") as f:
                spec = json.load(f)
        except OSError as e:
            raise SpecError(f"cannot read spec {spec_path}: {e.strerror}") from None
        except ValueError as e:  # JSONDecodeError and UnicodeDecodeError
            raise SpecError(f"spec {spec_path} is not valid JSON: {e}") from None
        check_spec(spec)
        draw(spec, spec_path.parent)
    except SpecError as e:
        print(f"experiment_figure.py: {spec_path}: {e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
