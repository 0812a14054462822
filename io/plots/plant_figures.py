#!/usr/bin/env python3
"""Draws the simulated actuator's figures from the CSV files `ehlc plant` writes.

Usage: plant_figures.py DIR   (reads DIR/*.csv and DIR/dead_zones.csv, writes DIR/*.png)

characteristic.png  v x omega at 0, 15, 30 and 60 kg with the static dead-zone (paper Fig. 29)
drift.png           v x omega at the start and the end of the drift (paper Fig. 30)
p_sine.png          P regulator alone, sine reference: y and y_ref; omega; v (paper Fig. 6)
"""
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def dead_zone_lines(ax, lo, hi):
    for w in (lo, hi):
        ax.axvline(w, color="0.4", linestyle=":", linewidth=1)


def characteristic(out):
    zones = {int(float(r["load_kg"])): r for r in csv.DictReader(open(out / "dead_zones.csv"))}
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True, sharey=True)
    for ax, kg in zip(axes.flat, (0, 15, 30, 60)):
        d = read(out / f"characteristic_{kg}kg.csv")
        ax.plot(d["omega_rad_s"], [1000 * v for v in d["v_m_s"]], linewidth=0.8)
        z = zones[kg]
        dead_zone_lines(ax, float(z["lower_rad_s"]), float(z["upper_rad_s"]))
        ax.set_title(f"load {kg} kg")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("pump speed omega [rad/s]")
    for ax in axes[:, 0]:
        ax.set_ylabel("piston speed v [mm/s]")
    fig.suptitle("v x omega under P control, sine reference (dotted: static dead-zone)")
    fig.tight_layout()
    fig.savefig(out / "characteristic.png", dpi=110)


def drift(out):
    d = read(out / "drift.csv")
    t = d["t_s"]
    span = max(t)
    fig, ax = plt.subplots(figsize=(8, 5.5))
    for lo, hi, label in ((0.0, 20.0, "start"), (span - 20.0, span + 1, "end")):
        idx = [i for i, x in enumerate(t) if lo <= x < hi]
        acc = d["accumulator_pa"][idx[0]] / 1e5
        temp = d["temperature_c"][idx[0]]
        ax.plot([d["omega_rad_s"][i] for i in idx], [1000 * d["v_m_s"][i] for i in idx], linewidth=0.8,
                label=f"{label}: {acc:.1f} bar, {temp:.0f} C")
    ax.set_xlabel("pump speed omega [rad/s]")
    ax.set_ylabel("piston speed v [mm/s]")
    ax.set_title("v x omega before and after the pressure and temperature drift (60 kg)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "drift.png", dpi=110)


def p_sine(out):
    d = read(out / "p_sine.csv")
    z = {int(float(r["load_kg"])): r for r in csv.DictReader(open(out / "dead_zones.csv"))}[0]
    fig, ax = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    t = d["t_s"]
    ax[0].plot(t, [1000 * y for y in d["y_ref_m"]], label="y_ref", linewidth=1)
    ax[0].plot(t, [1000 * y for y in d["y_m"]], label="y", linewidth=1)
    ax[0].set_ylabel("position [mm]")
    ax[0].legend(loc="upper right")
    ax[1].plot(t, d["omega_rad_s"], linewidth=0.8)
    ax[1].axhspan(float(z["lower_rad_s"]), float(z["upper_rad_s"]), color="0.85", label="static dead-zone")
    ax[1].set_ylabel("pump speed omega [rad/s]")
    ax[1].legend(loc="upper right")
    ax[2].plot(t, [1000 * v for v in d["v_m_s"]], linewidth=0.8)
    ax[2].set_ylabel("piston speed v [mm/s]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle("P regulator alone, sine reference (paper Fig. 6)")
    fig.tight_layout()
    fig.savefig(out / "p_sine.png", dpi=110)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = Path(sys.argv[1])
    characteristic(out)
    drift(out)
    p_sine(out)


if __name__ == "__main__":
    main()
