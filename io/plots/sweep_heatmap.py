#!/usr/bin/env python3
"""Draws the heat map of an `ehlc sweep` from its sweep.csv.

Usage: sweep_heatmap.py DIR/sweep.csv   (writes DIR/heatmap.png, through a temporary file)

One row of panels per combination of the axes that are not the map's (oil temperature,
reference kind, amplitude, frequency); in each row three maps over added load (x) and
accumulator charge (y): the steady RMS error of the project's default (anticipation), that of
the paper's compensator inputs h*(y_ref, v, y), both in % of the amplitude on one colour bar,
and the learning gain (the error without learning over the error with it). A cell says its
value; "U" marks an unstable run, "S" a saturated one. Expected errors (a missing file, a CSV
without the columns) end with one line on stderr and exit status 1.
"""
import csv
import os
import sys
from collections import OrderedDict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise ValueError(f"{path}: no points")
    return rows


def grid(rows, key):
    loads = sorted({float(r["load_kg"]) for r in rows})
    pressures = sorted({float(r["accumulator_bar"]) for r in rows})
    z = np.full((len(pressures), len(loads)), np.nan)
    marks = [["" for _ in loads] for _ in pressures]
    for r in rows:
        i, j = pressures.index(float(r["accumulator_bar"])), loads.index(float(r["load_kg"]))
        z[i, j] = float(r[key])
        if key == "error_percent":
            marks[i][j] = ("U" if r["unstable"] == "1" else "") + ("S" if r["saturated"] == "1" else "")
        elif key == "error_paper_inputs_percent":
            marks[i][j] = ("U" if r["unstable_paper_inputs"] == "1" else "") + \
                ("S" if r["saturated_paper_inputs"] == "1" else "")
    return loads, pressures, z, marks


def draw(ax, loads, pressures, z, marks, norm, cmap, fmt):
    image = ax.imshow(z, origin="lower", aspect="auto", cmap=cmap, norm=norm)
    ax.set_xticks(range(len(loads)), [f"{v:g}" for v in loads])
    ax.set_yticks(range(len(pressures)), [f"{v:g}" for v in pressures])
    ax.set_xlabel("added load [kg]")
    ax.set_ylabel("accumulator [bar]")
    for i in range(len(pressures)):
        for j in range(len(loads)):
            if not np.isnan(z[i, j]):
                dark = norm(z[i, j]) < 0.5  # light text on the dark half of both colour maps
                ax.text(j, i, fmt.format(z[i, j]) + (" " + marks[i][j] if marks[i][j] else ""),
                        ha="center", va="center", fontsize=8, color="white" if dark else "black")
    return image


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: sweep_heatmap.py DIR/sweep.csv")
    src = Path(sys.argv[1])
    rows = read(src)
    groups = OrderedDict()
    for r in rows:
        key = (r["temperature_c"], r["reference"], r["amplitude_mm"], r["frequency_hz"])
        groups.setdefault(key, []).append(r)
    errors = [float(r[k]) for r in rows for k in ("error_percent", "error_paper_inputs_percent")]
    norm = matplotlib.colors.Normalize(vmin=0.0, vmax=max(2.0, max(errors)))
    gains = [float(r["learning_gain"]) for r in rows]
    gain_norm = matplotlib.colors.Normalize(vmin=0.0, vmax=max(1.0, max(gains)))
    fig, axes = plt.subplots(len(groups), 3, figsize=(14, 3.4 * len(groups) + 0.8), squeeze=False,
                             layout="constrained")
    for row, (key, members) in zip(axes, groups.items()):
        t, shape, amp, freq = key
        what = f"oil {t} C, {shape} {amp} mm at {freq} Hz"
        for ax, column, title, n, cmap, fmt in (
                (row[0], "error_percent", "default (anticipation)", norm, "viridis", "{:.2f}"),
                (row[1], "error_paper_inputs_percent", "paper's h*(y_ref, v, y)", norm, "viridis", "{:.2f}"),
                (row[2], "learning_gain", "learning gain (no learning / learning)", gain_norm, "magma", "{:.1f}x")):
            loads, pressures, z, marks = grid(members, column)
            image = draw(ax, loads, pressures, z, marks, n, cmap, fmt)
            ax.set_title(f"{title}\n{what}", fontsize=9)
        fig.colorbar(row[0].images[0], ax=row[:2].tolist(), label="steady RMS error [% of amplitude]")
        fig.colorbar(image, ax=row[2], label="learning gain [x]")
    fig.suptitle("ehlc sweep: steady error over load and accumulator charge (U unstable, S saturated)")
    out = src.with_name("heatmap.png")
    tmp = out.with_name(f".heatmap.png.tmp-{os.getpid()}")
    fig.savefig(tmp, format="png", dpi=110)
    os.replace(tmp, out)


if __name__ == "__main__":
    try:
        main()
    except (OSError, ValueError, KeyError) as e:
        print(f"sweep_heatmap.py: {e}", file=sys.stderr)
        sys.exit(1)
