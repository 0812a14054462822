#!/usr/bin/python3
"""The service's week (bench/bench_service.cpp): per simulated day, RSS and heap, threads and
descriptors, the settled error (and the day's load) and the model's version.

Usage: service_week_figure.py SERVICE_WEEK_JSON     (writes service-week.png beside it)
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    png = os.path.join(os.path.dirname(os.path.abspath(sys.argv[1])), "service-week.png")
    days = json.load(open(sys.argv[1]))["days"]
    d = [x["day"] for x in days]
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    ax[0].plot(d, [x["rss_kib"] / 1024 for x in days], "o-", label="RSS")
    ax[0].plot(d, [x["heap_bytes"] / 1048576 for x in days], "s-", label="heap in use")
    ax[0].set_ylabel("MiB")
    ax[0].legend()
    ax[1].plot(d, [x["threads"] for x in days], "o-", label="threads")
    ax[1].plot(d, [x["fds"] for x in days], "s-", label="descriptors")
    ax[1].legend()
    ax[2].plot(d, [x["settled_rms_mm"] for x in days], "o-")
    ax[2].set_ylabel("settled error RMS [mm]")
    if all("load_kg" in x for x in days):
        load = ax[2].twinx()
        load.step(d, [x["load_kg"] for x in days], "--", where="mid", color="gray")
        load.set_ylabel("load [kg]", color="gray")
    ax[3].plot(d, [x["version"] for x in days], "o-")
    ax[3].set_ylabel("model version")
    ax[3].set_xlabel("simulated day")
    fig.suptitle("ehlc serve, in process: a simulated week")
    fig.tight_layout()
    tmp = png + ".tmp.png"
    fig.savefig(tmp, dpi=100)
    os.replace(tmp, png)


if __name__ == "__main__":
    main()
