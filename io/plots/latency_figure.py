#!/usr/bin/env python3
"""Draws the latency benchmark's histograms from the latency.json `ehlc bench latency` writes.

Usage: latency_figure.py DIR/latency.json   (writes DIR/latency.png, through a temporary file)

One panel per rate x load condition (rows: rates, columns: loads): the wake-up latency of our
fast loop and of cyclictest, in the JSON's 1 us bins, count on a log scale, latency on a log
scale (the tails reach milliseconds), an empty bin left blank, the deadline (one period) dotted. The samples of 5 ms and
beyond, beyond the bins, are counted in the legend. Expected errors (a missing file, a JSON
without the keys) end with one line on stderr and exit status 1.
"""
import json
import math
import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SERIES = (("ours_wake", "ours", "C0"), ("cyclictest_wake", "cyclictest", "C1"))


def panel(ax, c):
    bin_us = c["histograms"]["bin_us"]
    for key, who, color in SERIES:
        h = c["histograms"][key]
        # Every bin up to the last one counted, the empty ones NaN: a gap on the log scale, not
        # a line drawn at 1 across them.
        last = max((b for b, _ in h["bins"]), default=0)
        y = [math.nan] * (last + 1)
        for b, n in h["bins"]:
            y[b] = n
        x = [(b + 0.5) * bin_us for b in range(last + 1)]
        p99 = c[who]["wake"]["p99_us"]
        beyond = f", {h['overflow']} beyond 5 ms" if h["overflow"] else ""
        ax.plot(x, y, drawstyle="steps-mid", linewidth=0.9, color=color, label=f"{who}: p99 {p99:g} us{beyond}")
        ax.plot(x, y, linestyle="none", marker=".", markersize=3, color=color)  # the lone bins of the tail
    ax.axvline(c["period_us"], color="0.3", linestyle=":", linewidth=1, label=f"deadline ({c['period_us']:g} us)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(bottom=0.5)
    rate = c["rate_hz"]
    rate_text = f"{rate // 1000} kHz" if rate % 1000 == 0 else f"{rate} Hz"
    ratio = c["ratios"]["p99"]
    ax.set_title(f"{rate_text}, {c['load']}: p99 ratio {ratio:.2f}, misses {c['ours']['misses']} / "
                 f"{c['cyclictest']['misses']}", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper right")


def draw(spec):
    doc = json.loads(spec.read_text())
    conditions = doc["conditions"]
    if not conditions:
        raise ValueError("no condition")
    rates = sorted({c["rate_hz"] for c in conditions})
    loads = list(dict.fromkeys(c["load"] for c in conditions))
    fig, axes = plt.subplots(len(rates), len(loads), figsize=(6.5 * len(loads), 4.2 * len(rates)), squeeze=False)
    for c in conditions:
        ax = axes[rates.index(c["rate_hz"])][loads.index(c["load"])]
        panel(ax, c)
    for ax in axes[-1]:
        ax.set_xlabel("wake-up latency [us]")
    for row in axes:
        row[0].set_ylabel("wake-ups per 1 us bin")
    machine = doc["machine"]
    fig.suptitle(f"Wake-up latency, our fast loop beside cyclictest (SCHED_FIFO {doc['settings']['priority']}, "
                 f"CPU {doc['settings']['cpu']}, interleaved blocks); kernel {machine['kernel_release']}",
                 fontsize=11)
    fig.tight_layout()
    png = spec.with_suffix(".png")
    tmp = png.with_name(png.name + ".tmp")
    try:
        fig.savefig(tmp, dpi=110, format="png")
        os.replace(tmp, png)
    finally:
        tmp.unlink(missing_ok=True)


def main(args):
    if len(args) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    try:
        draw(Path(args[0]))
    except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
        print(f"latency_figure.py: {args[0]}: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
