#!/usr/bin/python3
"""The latency benchmark's smoke run (ctest bench.latency.Smoke): the form of its results, never
their values (the figures depend on the machine; nothing here passes or fails on them).

First, in no time, bad command lines are refused with the option named and a non-zero exit, by
`ehlc bench latency` and ehlc_bench_latency alike (the same options). Then, as root, one run of
`ehlc bench latency --pairs 1 --block-seconds 2,3 --out TMP`, the default rates (1 kHz, 10 kHz)
and loads (quiet, loaded): 8 blocks, of 2 s at 1 kHz and 3 s (3 x 10^4 wake-ups) at 10 kHz, to keep
CI within its time. It checks that the run exits 0; that its last 12 lines
are figure lines (`figure <name> <value> <unit>`), 3 figures x 2 rates x 2 loads; that
latency.json parses, holds the four conditions, each with blocks that alternate ours,
cyclictest, ..., numbered in run order, and that every block spans block_seconds x rate periods,
with at least 3 x 10^4 wake-ups per 10 kHz block for cyclictest and, for ours, its wake-ups and the
ticks it skipped after overruns adding up to them; that latency.png is a PNG. Then, over DDS,
ehlc_bench_latency --dds (one 2 s pair at 1 kHz quiet, against an `ehlc plant-node` on the
test's own DDS domain): its 3 figure lines suffixed _dds, states and commands through the link, the block done. Not root: skipped
(exit 77), as the benchmark needs the real-time setup.

Usage: latency_smoke.py EHLC_BINARY EHLC_BENCH_LATENCY_BINARY DDS_DOMAIN
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import time

FIGURE = re.compile(r"^figure [a-z0-9_]+ [-+0-9.eE]+ [A-Za-z/%]+$")  # as bench/check_figures.sh
RATES = [1000, 10000]
LOADS = ["quiet", "loaded"]
BLOCK_SECONDS = {1000: 2, 10000: 3}
WAKEUPS_AT_10KHZ = 30000

failures = []


def fail(what):
    print(f"FAIL: {what}")
    failures.append(what)


def refuses(argv, option):
    """The command line is refused at once, non-zero, with `option` named."""
    r = subprocess.run(argv, capture_output=True, text=True, timeout=30)
    said = r.stdout + r.stderr
    if r.returncode == 0 or option not in said:
        fail(f"{' '.join(argv[1:])}: exit {r.returncode}, {option} not named: {said.strip()}")
    else:
        print(f"refused ({r.returncode}): {' '.join(argv[1:])}: {said.strip().splitlines()[-1]}")


def check_bad_command_lines(ehlc, bench):
    for prefix in ([ehlc, "bench", "latency"], [bench]):
        refuses(prefix + ["--loads", "heavy"], "--loads")
        refuses(prefix + ["--rates", "3000"], "--rates")
        refuses(prefix + ["--rates", "1000,1000"], "--rates")
        refuses(prefix + ["--block-seconds", "0.5"], "--block-seconds")
        refuses(prefix + ["--block-seconds", "2,10,10"], "--block-seconds")
        refuses(prefix + ["--dds", "--domain", "300"], "--domain")


def check_blocks(condition):
    rate = condition["rate_hz"]
    name = f"{rate} Hz {condition['load']}"
    blocks = condition["blocks"]
    if len(blocks) != 2:
        fail(f"{name}: {len(blocks)} blocks, not 2 (one pair)")
    for i, b in enumerate(blocks):
        expected = "ours" if i % 2 == 0 else "cyclictest"
        if b["program"] != expected:
            fail(f"{name}: block {i} is {b['program']}'s, not {expected}'s: the blocks do not alternate")
        if b["ticks"] != BLOCK_SECONDS[rate] * rate or condition["block_seconds"] != BLOCK_SECONDS[rate]:
            fail(f"{name}: block {b['index']} spans {b['ticks']} periods, not {BLOCK_SECONDS[rate] * rate}")
        if b["program"] == "cyclictest" and b["wakeups"] != b["ticks"]:
            fail(f"{name}: cyclictest's block {b['index']} has {b['wakeups']} wake-ups of {b['ticks']}")
        if b["program"] == "ours" and b["stop"] == "done" and b["wakeups"] + b["skipped_ticks"] != b["ticks"]:
            fail(f"{name}: our block {b['index']}: {b['wakeups']} wake-ups + {b['skipped_ticks']} skipped "
                 f"ticks != {b['ticks']}")
        if rate == 10000 and b["ticks"] < WAKEUPS_AT_10KHZ:
            fail(f"{name}: block {b['index']} spans fewer than {WAKEUPS_AT_10KHZ} periods")
        print(f"block {b['index']}: {name} {b['program']:10} {b['wakeups']:7} wake-ups of {b['ticks']} periods, "
              f"p99 {b['p99_us']} us, {b['misses']} misses")
    return [b["index"] for b in blocks]


def check_results(out_dir):
    try:
        with open(os.path.join(out_dir, "latency.json")) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"latency.json: {e}")
        return
    conditions = doc.get("conditions", [])
    found = [(c["rate_hz"], c["load"]) for c in conditions]
    wanted = [(r, l) for r in RATES for l in LOADS]
    if found != wanted:
        fail(f"latency.json: conditions {found}, not {wanted}")
    indices = []
    for c in conditions:
        indices += check_blocks(c)
        for who in ("ours", "cyclictest"):
            if c[who]["wake"]["count"] == 0:
                fail(f"{c['rate_hz']} Hz {c['load']}: no wake-up of {who}'s merged")
    if sorted(indices) != list(range(len(indices))):
        fail(f"the blocks' run order is not 0..{len(indices) - 1}: {indices}")
    try:
        with open(os.path.join(out_dir, "latency.png"), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail("latency.png is not a PNG")
    except OSError as e:
        fail(f"latency.png: {e}")


def check_over_dds(bench, domain, out_dir):
    """ehlc_bench_latency --dds: one pair at 1 kHz quiet, ours against an `ehlc plant-node`."""
    start = time.monotonic()
    r = subprocess.run([bench, "--dds", "--domain", domain, "--rates", "1000", "--loads", "quiet",
                        "--pairs", "1", "--block-seconds", "2", "--out", out_dir],
                       capture_output=True, text=True, timeout=120)
    print(r.stdout + r.stderr)
    print(f"the run over DDS took {time.monotonic() - start:.0f} s")
    if r.returncode != 0:
        fail(f"ehlc_bench_latency --dds exited {r.returncode}")
        return
    tail = r.stdout.rstrip("\n").splitlines()[-3:]
    if len(tail) != 3 or not all(FIGURE.match(line) and line.split()[1].endswith("_1khz_quiet_dds") for line in tail):
        fail(f"over DDS, the last 3 lines are not the _1khz_quiet_dds figure lines: {tail}")
    try:
        with open(os.path.join(out_dir, "latency.json")) as f:
            doc = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"over DDS, latency.json: {e}")
        return
    if not doc["settings"].get("dds"):
        fail("over DDS, latency.json's settings do not say so")
    ours = [b for c in doc["conditions"] for b in c["blocks"] if b["program"] == "ours"]
    if len(ours) != 1 or "dds" not in ours[0]:
        fail(f"over DDS, our block has no link figures: {ours}")
        return
    b = ours[0]
    print(f"over DDS: {b['wakeups']} wake-ups, {b['dds']['states']} states, {b['dds']['commands']} commands, "
          f"{b['sensor_misses']} sensor misses, tick 0 {b['start_shift_periods']} periods late, stop {b['stop']}")
    if b["dds"]["states"] == 0 or b["dds"]["commands"] == 0:
        fail("over DDS, no state or no command went through the link")
    if b["stop"] != "done":
        fail(f"over DDS, our block ended on {b['stop']}, not done")


def main(args):
    if len(args) != 3:
        print(__doc__)
        return 2
    ehlc, bench, domain = args
    check_bad_command_lines(ehlc, bench)
    if os.geteuid() != 0:
        print("not root: the run itself is skipped (the benchmark needs SCHED_FIFO and mlockall)")
        return 1 if failures else 77
    with tempfile.TemporaryDirectory() as work:
        out_dir = os.path.join(work, "out")
        start = time.monotonic()
        lengths = ",".join(str(BLOCK_SECONDS[rate]) for rate in RATES)
        r = subprocess.run([ehlc, "bench", "latency", "--pairs", "1", "--block-seconds", lengths,
                            "--out", out_dir], capture_output=True, text=True, timeout=280)
        print(r.stdout + r.stderr)
        print(f"the run took {time.monotonic() - start:.0f} s")
        if r.returncode != 0:
            fail(f"ehlc bench latency exited {r.returncode}")
        tail = r.stdout.rstrip("\n").splitlines()[-12:]
        if len(tail) != 12 or not all(FIGURE.match(line) for line in tail):
            fail("the last 12 lines are not all figure lines")
        check_results(out_dir)
        check_over_dds(bench, domain, os.path.join(work, "dds"))
    print("PASS" if not failures else f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
