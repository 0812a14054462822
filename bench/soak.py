#!/usr/bin/python3
"""The soak: the controller node in real time over DDS for a long run, its resources watched.

A real-time plant node (`ehlc plant-node --timing realtime --rt`, on CPU 0: its loop at SCHED_FIFO 62)
and the controller (`ehlc run --dds --timing realtime --rt`) run scenarios/dds/first-run.toml
(its run 'learning', indirect compensation learning from the start) for --seconds instead of 30; `ehlc echo` takes the
controller's loop statistics (one sample a second). Every half second the controller's RSS
(VmRSS), its open descriptors (/proc/PID/fd) and its threads (/proc/PID/status) are sampled.

It checks, and exits 1 naming each that fails:
  - RSS grows at most 1 MiB from 10 s into the run to its end;
  - the descriptor and thread counts at the run's start (1 s in) equal those at its end;
  - zero commands lost by sequence number (the plant node counts the gaps);
  - the run ends done (exit 0) and settles within 2.5 % RMS (the last reference period).
It measures, and says, without failing on it: the heap in use as the controller's loop
statistics give it (mallinfo2), so that what the runtime's heap reserve keeps out of RSS is
still seen (it grows by a few hundred bytes a second under real-time timing; Cyclone DDS keeps
freed samples and history nodes in pools of up to 8192 entries each, which may be what fills:
docs/reliability.md, Soak); and whether the wake-up latency p99 of the last 10 s
is within 1.2x of the first 10 s's, or, where it rose more, whether cyclictest rose as much
beside it. cyclictest runs beside the loop all along (SCHED_FIFO 80, the same period: the fast
thread's settings; one thread on CPU 1, the peer, and one on CPU 0, beside the plant node); the
drift is ours (last over first) over cyclictest's. Each
window's p99 is the median of its ten 1-s p99 figures (the controller publishes one a second;
cyclictest's are taken from its samples the same way). A timing is a figure, never a test's
verdict (the project's rule), and here for a reason measured: this VM's latency is not
stationary (cyclictest alone gave 5-s p99 figures from 46 us to 1942 us in one minute; five 60 s
soaks gave ours 0.62x to 3.37x, and cyclictest beside it, in the three that ran it, 0.46x to 2.53x).
Figures as the last lines (`figure <name> <value> <unit>`). CI runs 60 s (ctest bench.soak.Short,
alone); `python3 bench/soak.py build/release/ehlc --seconds 3600` is the hour (docs/reliability.md).
Not root: skipped (exit 77), as the real-time setup is part of what is soaked.

Usage: soak.py EHLC_BINARY [--seconds S] [--domain D] [--out FILE.json]
"""
import argparse
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SCENARIO = os.path.join(HERE, "..", "scenarios", "dds", "first-run.toml")
RSS_GROWTH_KIB = 1024
P99_RATIO = 1.2
WINDOW_S = 10
STALL_US = 10000      # a cyclictest sample this late is kept with its time (peer_seconds)
STALL_NEAR_S = 2.0    # a stall this near a stop is taken as its cause
# The product's defaults: the plant node's command watchdog (50 periods) and the controller's
# sensor timeout (rt/safety.h, 50 ms). Until issue 30 the soak ran with 1000 periods and 0.5 s:
# the controller's polling I/O thread held the plant's receive thread off CPU 0 for up to a
# second (docs/reliability.md, Soak). --watchdog-periods and --sensor-timeout set others.
WATCHDOG_PERIODS = 50
SENSOR_TIMEOUT_S = 0.05


CHILDREN = []  # every process the soak starts: killed at the end, however it ends


def start(argv, **kw):
    p = subprocess.Popen(argv, **kw)
    CHILDREN.append(p)
    return p


def stop_children():
    for p in CHILDREN:
        if p.poll() is None:
            p.kill()
            p.wait()


def proc_sample(pid):
    """(RSS KiB, threads, descriptors) of a process, or None once it is gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            status = f.read()
        fds = len(os.listdir(f"/proc/{pid}/fd"))
    except (FileNotFoundError, ProcessLookupError):
        return None
    rss = re.search(r"^VmRSS:\s+(\d+) kB", status, re.M)
    threads = re.search(r"^Threads:\s+(\d+)", status, re.M)
    if rss is None or threads is None:
        return None  # exited, not yet reaped: a zombie has no memory to report
    return int(rss.group(1)), int(threads.group(1)), fds


def scenario_for(seconds, into, sensor_timeout_s):
    """The first run's scenario with its run's length (`seconds` under [control]) set to `seconds`
    and its sensor timeout to `sensor_timeout_s`."""
    with open(SCENARIO) as f:
        text = f.read()
    timeout = re.compile(r"(?m)^sensor_timeout_s = [0-9.]+$")
    if len(timeout.findall(text)) != 1:
        sys.exit(f"{SCENARIO}: no single 'sensor_timeout_s = ...'")
    text = timeout.sub(f"sensor_timeout_s = {float(sensor_timeout_s)}", text)
    control = re.search(r"(?ms)^\[control\]$.*?(?=^\[)", text)
    line = re.compile(r"(?m)^seconds = [0-9.]+")
    if control is None or len(line.findall(control.group(0))) != 1:
        sys.exit(f"{SCENARIO}: no single 'seconds = ...' under [control]")
    text = text[:control.start()] + line.sub(f"seconds = {float(seconds)}", control.group(0)) + text[control.end():]
    path = os.path.join(into, "soak.toml")
    with open(path, "w") as f:
        f.write(text)
    return path


def wait_for(path, pattern, seconds):
    until = time.monotonic() + seconds
    while time.monotonic() < until:
        try:
            with open(path) as f:
                if re.search(pattern, f.read(), re.M):
                    return True
        except FileNotFoundError:
            pass
        time.sleep(0.05)
    return False


def window_p99(stats, first_tick, last_tick):
    """The median of the per-second p99 wake-up latencies (us) of the samples whose interval
    ended within [first_tick, last_tick]."""
    p = [s["wake_latency_p99_s"] * 1e6 for s in stats if first_tick < s["ticks"] <= last_tick]
    return (statistics.median(p), len(p)) if p else (float("nan"), 0)


def peer_seconds(path, rate):
    """cyclictest -v's samples ("thread: index: latency us"): per thread (0 on CPU 0, 1 on CPU 1),
    one p99 a second, the worst three as (latency us, seconds in), and every sample of at least
    STALL_US on both threads (a stall, for attributing a stop by its time)."""
    per = int(rate)
    values = {0: [], 1: []}
    with open(path) as f:
        for line in f:
            m = re.match(r"^\s*([01]):\s+(\d+):\s+(\d+)", line)
            if m:
                values[int(m.group(1))].append(int(m.group(3)))
    interval_us = 1e6 / rate
    p99, worst, stalls = {}, {}, []
    for thread, v in values.items():
        # Each sample's time: cyclictest skips the periods a late wake-up passed (its timerthread
        # advances `next` past `now`), so the samples' count alone falls behind after each stall.
        at, due = [], 0.0
        for us in v:
            due += interval_us
            at.append(round((due + us) / 1e6, 1))
            due += (us // interval_us) * interval_us
        stalls += [(us, at[i]) for i, us in enumerate(v) if us >= STALL_US]
        p99[thread] = []
        for i in range(0, len(v) - per + 1, per):
            w = sorted(v[i:i + per])
            p99[thread].append(float(w[int(0.99 * len(w))]))
        top = sorted(range(len(v)), key=lambda i: v[i], reverse=True)[:3]
        worst[thread] = [(v[i], at[i]) for i in top]
    return p99, worst, stalls


def peer_window(p99, first_s, last_s):
    w = p99[first_s:last_s]
    return (statistics.median(w), len(w)) if w else (float("nan"), 0)


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("ehlc")
    a.add_argument("--seconds", type=float, default=60.0)
    a.add_argument("--domain", type=int, default=0)
    a.add_argument("--out", help="the figures and samples as JSON")
    a.add_argument("--watchdog-periods", type=int, default=WATCHDOG_PERIODS,
                   help="the plant node's command watchdog (default: the product's, 50)")
    a.add_argument("--sensor-timeout", type=float, default=SENSOR_TIMEOUT_S,
                   help="the controller's sensor timeout in s (default: the product's, 0.05)")
    args = a.parse_args()
    if args.seconds < 2 * WINDOW_S + 5:
        sys.exit(f"--seconds {args.seconds}: at least {2 * WINDOW_S + 5} (two {WINDOW_S} s windows apart)")
    if os.geteuid() != 0:
        print("skipped: the soak runs the controller with its real-time setup (--rt), which needs root")
        return 77
    work = tempfile.mkdtemp(prefix="ehlc-soak-")
    scenario = scenario_for(args.seconds, work, args.sensor_timeout)
    limit = str(args.seconds + 120)
    common = ["--domain", str(args.domain), "--max-seconds", limit]
    plant_log, ctl_log = os.path.join(work, "plant.log"), os.path.join(work, "controller.log")
    plant = start(["taskset", "-c", "0", args.ehlc, "plant-node", scenario, "--rt", "--require-rt",
                              "--timing", "realtime", "--watchdog-periods", str(args.watchdog_periods)] + common,
                             stdout=open(plant_log, "w"), stderr=subprocess.STDOUT)
    echo = start([args.ehlc, "echo", "ehlc_loop_statistics", "--json", "--actuator", "1"] + common,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    loop_stats = []
    def read_statistics():
        for line in echo.stdout:
            try:
                loop_stats.append(json.loads(line))
            except ValueError:
                pass  # not a sample
    reader = threading.Thread(target=read_statistics)
    reader.start()
    out_dir = os.path.join(work, "out")
    ctl = start([args.ehlc, "run", scenario, "--dds", "--timing", "realtime", "--rt", "--run", "learning",
                            "--no-plots", "--out", out_dir] + common,
                           stdout=open(ctl_log, "w"), stderr=subprocess.STDOUT)
    failures = []
    if not wait_for(plant_log, r"^plant     run 'learning' \(1 of 1\)", 120):
        failures.append("the run did not start within 120 s")
    started = time.monotonic()
    # The peer, for as long as the run: cyclictest with the fast thread's settings, one thread on
    # each CPU (thread 1 on the fast thread's CPU 1 is the peer; thread 0 shares CPU 0 with the
    # plant node and says whether a stall there was the machine's).
    peer_log = os.path.join(work, "cyclictest.txt")
    period_us = 1000  # first-run.toml's period, the default 1 ms
    # -d 0: every thread at the period (cyclictest's default distance of 500 us ran thread 1 at
    # 1.5 ms, so its samples' times read 1.5x short and its p99s were of another period).
    peer = start(["cyclictest", "-q", "-m", "-t", "2", "-d", "0", "-p", "80", "-a", "0,1", "-i", str(period_us),
                             "-l", str(int(args.seconds * 1e6 / period_us)), "-v"],
                            stdout=open(peer_log, "w"), stderr=subprocess.STDOUT)
    samples = []  # (seconds into the run, rss KiB, threads, fds)
    while ctl.poll() is None:
        s = proc_sample(ctl.pid)
        t = time.monotonic() - started
        if s is not None and t <= args.seconds:
            samples.append((t,) + s)
        time.sleep(0.5)
    ctl_rc = ctl.wait()
    plant.wait(timeout=60)
    try:  # cyclictest runs the whole length: a run that ended early ends it
        peer.wait(timeout=60 if ctl_rc == 0 else 2)
    except subprocess.TimeoutExpired:
        peer.send_signal(signal.SIGINT)
        peer.wait(timeout=10)
    echo.terminate()
    reader.join(timeout=10)
    with open(ctl_log) as f:
        ctl_text = f.read()
    with open(plant_log) as f:
        plant_text = f.read()
    if ctl_rc != 0:
        failures.append(f"the controller exited {ctl_rc}")
    lost = re.search(r"commands \((\d+) lost by sequence number[;)]", plant_text)
    commands_lost = int(lost.group(1)) if lost else -1
    over = re.search(r"; (\d+) passed over for a newer one\)", plant_text)
    passed_over = int(over.group(1)) if over else -1
    if commands_lost != 0:
        failures.append(f"commands lost by sequence number: {commands_lost if lost else 'not reported'}")
    # The longest wait for a command at the plant, and how old the command ending it was: near the
    # gap, written on time and held back on the way; young, written late (io/nodes/src/plant_realtime.cpp, plant_summary.cpp).
    holds_m = re.search(r"\), (\d+) watchdog holds", plant_text)
    holds = int(holds_m.group(1)) if holds_m else -1
    gaps_line = re.search(r"longest gaps between commands: (.*)", plant_text)
    gaps = [tuple(float(x) for x in g) for g in
            re.findall(r"([0-9.]+) ms at ([0-9.]+) s \((\d+) commands to sequence \d+, the first written ([-0-9.]+) ms "
                       r"after the last before, over ([-0-9.]+) ms", gaps_line.group(1))] if gaps_line else []
    gap_ms, gap_at, gap_count, gap_after, _ = gaps[0] if gaps else (-1.0, -1.0, -1, -1.0, -1.0)
    metrics = {}
    try:
        with open(os.path.join(out_dir, "learning", "metrics.json")) as f:
            metrics = json.load(f)
    except (OSError, ValueError) as e:
        failures.append(f"no metrics.json: {e}")
    rms = metrics.get("rms_error_last_periods_percent", float("nan"))
    if not rms <= 2.5:
        failures.append(f"settled RMS error {rms} %, more than 2.5 %")

    steady = [s for s in samples if s[0] >= WINDOW_S]
    edge = [s for s in samples if 1.0 <= s[0] <= args.seconds - 1.0]
    if not steady or not edge:
        failures.append(f"too few resource samples ({len(samples)})")
        steady = edge = samples or [(0, 0, 0, 0)]
    rss_start, rss_end = steady[0][1], steady[-1][1]
    rss_growth = max(s[1] for s in steady) - rss_start
    # The heap in use, from the loop statistics after the first 10 s (KiB), as RSS is.
    heap = [(s["ticks"], s["heap_in_use_bytes"] // 1024, s["heap_system_bytes"] // 1024) for s in loop_stats
            if "heap_in_use_bytes" in s]
    steady_heap = [h for h in heap if h[0] >= WINDOW_S * 1000]  # first-run.toml's 1 kHz
    if not steady_heap:
        failures.append(f"no heap figures in the loop statistics ({len(heap)} samples)")
        steady_heap = [(0, 0, 0)]
    heap_start, heap_end = steady_heap[0][1], steady_heap[-1][1]
    heap_growth = max(h[1] for h in steady_heap) - heap_start
    heap_system_end = steady_heap[-1][2]
    threads_delta, fds_delta = edge[-1][2] - edge[0][2], edge[-1][3] - edge[0][3]
    if rss_growth > RSS_GROWTH_KIB:
        failures.append(f"RSS grew {rss_growth} KiB after {WINDOW_S} s (at most {RSS_GROWTH_KIB})")
    if threads_delta != 0:
        failures.append(f"threads: {edge[0][2]} at the start, {edge[-1][2]} at the end")
    if fds_delta != 0:
        failures.append(f"descriptors: {edge[0][3]} at the start, {edge[-1][3]} at the end")

    # The tick rate, as the loop statistics count it (ticks so far, the interval each covers).
    steps = [(b["ticks"] - a["ticks"]) / b["interval_s"] for a, b in zip(loop_stats, loop_stats[1:])
             if b["interval_s"] > 0]
    rate = statistics.median(steps) if steps else 1000.0
    ticks = max((s["ticks"] for s in loop_stats), default=0)
    window = int(WINDOW_S * rate)
    first, n_first = window_p99(loop_stats, 0, window)
    last, n_last = window_p99(loop_stats, ticks - window, ticks)
    ratio = last / first if first > 0 else float("nan")
    peer_by_cpu, peer_worst, peer_stalls = peer_seconds(peer_log, rate)
    peer_p99 = peer_by_cpu[1]
    seconds_run = len(peer_p99)
    peer_first, _ = peer_window(peer_p99, 0, WINDOW_S)
    peer_last, _ = peer_window(peer_p99, seconds_run - WINDOW_S, seconds_run)
    peer_ratio = peer_last / peer_first if peer_first > 0 else float("nan")
    drift = ratio / peer_ratio if peer_ratio > 0 else float("nan")
    if n_first < WINDOW_S - 2 or n_last < WINDOW_S - 2 or seconds_run < 2 * WINDOW_S:
        failures.append(f"loop statistics: {n_first} samples in the first {WINDOW_S} s, {n_last} in the last; "
                        f"{seconds_run} s of cyclictest")
    # Ours within 1.2x of its first window's, or, where it rose more, cyclictest rose as much
    # beside it: measured and said, not failed on (a figure, as every timing: see the top).
    latency_held = ratio <= P99_RATIO or drift <= P99_RATIO

    # A hold or a trip is the product's fault unless the machine itself stalled that long, then:
    # cyclictest beside it, on either CPU, woke at least the watchdog's span (or the sensor
    # timeout) late within STALL_NEAR_S of the stop (the controller's, or the plant's hold). A
    # stall at another time says nothing about this one.
    stall_ms = min(args.watchdog_periods * period_us / 1000.0, args.sensor_timeout * 1000.0)
    stop_m = re.search(r"stop from tick \d+ \(([0-9.]+) s\)", ctl_text)
    hold_m = re.search(r"step (\d+): command watchdog", plant_text)
    stop_s = float(stop_m.group(1)) if stop_m else (int(hold_m.group(1)) * period_us / 1e6 if hold_m else None)
    peer_all = peer_stalls + [w for cpu in (0, 1) for w in peer_worst[cpu]]
    near = [w for w in peer_stalls if stop_s is not None and abs(w[1] - stop_s) <= STALL_NEAR_S and w[0] >= stall_ms * 1000]
    if stop_s is None:
        machine = "no stop or hold time in the logs: not attributed"
    elif near:
        us, at = max(near)
        machine = f"cyclictest beside it stalled {us / 1000:.1f} ms at {at} s, the stop at {stop_s:.1f} s: the machine's"
    else:
        longest = max(peer_all, default=(-1, -1))
        machine = (f"cyclictest beside it not {stall_ms:.0f} ms late within {STALL_NEAR_S:.0f} s of the stop at "
                   f"{stop_s:.1f} s (its longest {longest[0] / 1000:.1f} ms at {longest[1]} s): not the machine's")
    failures = [f"{f}; {machine}" if f.startswith("the controller exited") else f for f in failures]
    if holds != 0:
        failures.append(f"watchdog holds at the plant: {holds if holds_m else 'not reported'}; {machine}")
    dds = metrics.get("dds", {})
    print(f"soak: {args.seconds:.0f} s in real time over DDS, {len(samples)} resource samples, "
          f"{len(loop_stats)} loop-statistics samples")
    print(f"  RSS {rss_start} KiB at {WINDOW_S} s, {rss_end} KiB at the end (largest growth {rss_growth} KiB); "
          f"threads {edge[0][2]} -> {edge[-1][2]}; descriptors {edge[0][3]} -> {edge[-1][3]}")
    print(f"  heap in use {heap_start} KiB at {WINDOW_S} s, {heap_end} KiB at the end (largest growth {heap_growth} KiB); "
          f"{heap_system_end} KiB taken from the system at the end")
    print(f"  wake-up p99 (median of 1-s figures): first {WINDOW_S} s {first:.1f} us, last {WINDOW_S} s {last:.1f} us "
          f"({ratio:.2f}x); cyclictest beside it {peer_first:.0f} us, {peer_last:.0f} us ({peer_ratio:.2f}x); "
          f"drift {drift:.2f}x: {'within' if latency_held else 'NOT within'} {P99_RATIO}x")
    for cpu in (0, 1):
        print(f"  cyclictest on CPU {cpu}: worst " +
              ", ".join(f"{us} us at {at} s" for us, at in peer_worst[cpu]))
    print(f"  the product's defaults: the plant's watchdog {args.watchdog_periods} periods, the sensor timeout "
          f"{args.sensor_timeout * 1000:.0f} ms; watchdog holds {holds}; controller exit {ctl_rc}")
    print(f"  commands lost {commands_lost} ({passed_over} passed over for a newer one), "
          f"states {dds.get('states')} ({dds.get('states_lost')} lost), "
          f"sensor misses {metrics.get('sensor_misses')}, settled RMS {rms:.3f} %")
    print("  longest gaps between commands at the plant: " +
          ", ".join(f"{g:.1f} ms at {at:.1f} s ({n:.0f} commands then, the first written {after:.1f} ms after "
                    f"the last before, over {over:.1f} ms)" for g, at, n, after, over in gaps))
    figures = [("soak_seconds", args.seconds, "s"), ("soak_rss_start", rss_start, "KiB"),
               ("soak_rss_end", rss_end, "KiB"), ("soak_rss_growth", rss_growth, "KiB"),
               ("soak_heap_in_use_start", heap_start, "KiB"), ("soak_heap_in_use_end", heap_end, "KiB"),
               ("soak_heap_in_use_growth", heap_growth, "KiB"), ("soak_heap_system_end", heap_system_end, "KiB"),
               ("soak_threads_delta", threads_delta, "threads"), ("soak_descriptors_delta", fds_delta, "fds"),
               ("soak_p99_first", round(first, 1), "us"), ("soak_p99_last", round(last, 1), "us"),
               ("soak_p99_ratio", round(ratio, 3), "x"), ("soak_peer_p99_first", peer_first, "us"),
               ("soak_peer_p99_last", peer_last, "us"),
               ("soak_peer_max_cpu0", peer_worst[0][0][0] if peer_worst[0] else -1, "us"),
               ("soak_peer_max_cpu1", peer_worst[1][0][0] if peer_worst[1] else -1, "us"), ("soak_p99_drift", round(drift, 3), "x"),
               ("soak_p99_within", 1 if latency_held else 0, "bool"), ("soak_commands_lost", commands_lost, "commands"),
               ("soak_commands_passed_over", passed_over, "commands"),
               ("soak_watchdog_holds", holds, "holds"), ("soak_command_gap_max", round(gap_ms, 1), "ms"), ("soak_command_gap_written_after", round(gap_after, 1), "ms"),
               ("soak_states_lost", dds.get("states_lost", -1), "states"), ("soak_rms_error", round(rms, 3), "%")]
    if args.out:
        with open(args.out + ".tmp", "w") as f:
            json.dump({"figures": {n: v for n, v, _ in figures}, "samples": samples, "loop_statistics": loop_stats,
                       "failures": failures}, f)
        os.replace(args.out + ".tmp", args.out)
    for what in failures:
        print(f"FAIL: {what}")
    if failures:
        print("--- controller\n" + "\n".join(ctl_text.splitlines()[-15:]))
        print("--- plant\n" + "\n".join(plant_text.splitlines()[-8:]))
    shutil.rmtree(work, ignore_errors=True)
    for n, v, u in figures:
        print(f"figure {n} {v} {u}")
    return 1 if failures else 0


if __name__ == "__main__":
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # a kill or ctest's timeout: the children too
    try:
        rc = main()
    finally:
        stop_children()
    sys.exit(rc)
