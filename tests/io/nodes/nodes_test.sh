#!/usr/bin/env bash
# The DDS nodes end to end, each process its own participant on loopback:
#   stepped    a plant node and `ehlc run --dds` (the noisy test scenario, both runs, stepped)
#              give the in-process run's command hashes, final rule base and telemetry
#   two-axes   two plant nodes and two controllers on one domain (axes 1 and 2), each with its
#              single-axis command hash, `ehlc echo` following axis 2 alone
#   ddsperf    ddsperf ping/pong on the same domain and configuration while our nodes run, and
#              `ehlc topics` listing its participants and topics beside ours
#   refusals   a plant node at another time scale: both nodes refuse the run, naming the fields;
#              a controller whose plant dies mid-run ends it and exits non-zero; a real-time
#              plant whose controller dies holds (its command watchdog) and says so; a controller
#              stalled (SIGSTOP) past the plant's watchdog trips on DRIVE_HELD when it resumes
#   kill       the controller killed (SIGKILL) while a real-time plant node lifts +60 kg: the
#              plant's command watchdog closes the load-holding valve, the piston moves < 1 mm in 30 s
#   enable     `ehlc run --dds --enable request`: each run on an operator's `ehlc axis enable`; the
#              plant killed mid-run trips the controller (sensor stale), which stays faulted when
#              the plant comes back: an enable is refused until `ehlc axis reset`, and only then
#              does the next run start
#   loss       the plant's round trips (--latency-out), its commands stamped at their delivery;
#              10 % of the plant's states lost (Cyclone's Internal/Test/XmitLossiness on the plant
#              node; best-effort state in real time): the controller holds the last state,
#              counts the lost ones by sequence number (10 +- 2 % of those sent), and settles
#              within 1.2x of the same 12 s run without loss; neither run trips
#   exposure   both nodes on a configuration they cannot read as loopback, unsecured: each warns
#              at its start, on stdout and as an EVENT_WARNING; on the loopback default neither does
#   stall      the plant node's process stopped (SIGSTOP) for 150 ms, three times, in a real-time
#              run (inside its 1000-period command watchdog): no command is lost by sequence
#              number (the commands' keep-last 1024 holds what the controller wrote meanwhile),
#              the plant passes over the queued ones for the newest, nothing holds or trips; its
#              longest wait between commands is a stall's, ended by the commands queued meanwhile
# Usage: nodes_test.sh CASE EHLC_BINARY SOURCE_DIR DOMAIN. Every process has --max-seconds and
# lives in this script's process group, killed when it ends.
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, json, finish (tests/lib.sh)
# A job stopped by a case (SIGSTOP) is continued first, or its SIGTERM would wait for ever.
on_exit kill_jobs --cont
case=$1
ehlc=$2
src=$3
domain=$4
limit=50
# wait_for FILE PATTERN: until grep finds PATTERN in FILE (20 s at most).
wait_for() {
  for _ in $(seq 200); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}

# in_process SCENARIO OUT [ARGS...]: the offline run.
in_process() {
  local scenario=$1 out=$2; shift 2
  "$ehlc" run "$scenario" --out "$out" --no-plots "$@" >"$out.log" 2>&1 || { fail "in-process run of $scenario"; show "$out.log"; }
}

# over_dds SCENARIO OUT AXIS [ARGS...]: a plant node and a controller for one axis, stepped
# unless ARGS say otherwise (the plant's: PLANT_ARGS, PLANT_ENV); waits for both.
over_dds() {
  local scenario=$1 out=$2 axis=$3; shift 3
  env "${PLANT_ENV[@]}" "$ehlc" plant-node "$scenario" --domain "$domain" --actuator "$axis" --max-seconds $limit \
    "${PLANT_ARGS[@]}" \
    >"$out.plant.log" 2>&1 &
  local plant=$!
  "$ehlc" run "$scenario" --dds --domain "$domain" --actuator "$axis" --max-seconds $limit --out "$out" --no-plots "$@" \
    >"$out.log" 2>&1 || { fail "controller of axis $axis ($scenario)"; show "$out.log" "$out.plant.log"; }
  wait "$plant" || { fail "plant node of axis $axis"; show "$out.plant.log"; }
}

same_hash() {  # same_hash WHAT A/metrics.json B/metrics.json
  local a b
  a=$(json "$2" "d['command_hash']")
  b=$(json "$3" "d['command_hash']")
  [ "$a" = "$b" ] || fail "$1: command hash $b over DDS, $a in process"
}

PLANT_ARGS=()
PLANT_ENV=()  # the plant node's environment beside ours (env NAME=VALUE...)
scenario="$src/tests/io/nodes/scenarios/stepped-noisy.toml"
case "$case" in
  stepped)
    in_process "$scenario" "$work/local"
    over_dds "$scenario" "$work/dds" 1
    for run in learning no-learning; do
      same_hash "$run" "$work/local/$run/metrics.json" "$work/dds/$run/metrics.json"
      cmp -s "$work/local/$run/telemetry.csv" "$work/dds/$run/telemetry.csv" || fail "$run: telemetry.csv differs"
    done
    cmp -s "$work/local/learning/final-model.ehlc" "$work/dds/learning/final-model.ehlc" ||
      fail "learning: the final rule base over DDS differs from the in-process one"
    applied=$(json "$work/dds/learning/metrics.json" "d['snapshots']['applied']")
    [ "$applied" -ge 2 ] || fail "learning: only $applied snapshot activations"
    # 3000 steps of the run, then the controller's safe stop (stepped too), each step answered.
    steps=$(sed -n "s/^plant     run 'no-learning': \([0-9]*\) steps, \([0-9]*\) commands.*/\1 \2/p" "$work/dds.plant.log")
    read -r served answered <<<"${steps:-0 0}"
    [ "$served" -gt 3000 ] && [ "$served" -eq "$answered" ] ||
      { fail "the plant node served $served steps ($answered commands) of the second run, not 3000 and the stop"; show "$work/dds.plant.log"; }
    ;;
  two-axes)
    for axis in 1 2; do in_process "$scenario" "$work/local$axis" --run "$([ $axis = 1 ] && echo learning || echo no-learning)"; done
    "$ehlc" echo ehlc_telemetry --domain "$domain" --actuator 2 --json --count 200 --max-seconds $limit >"$work/echo" 2>&1 &
    echo_pid=$!
    sleep 0.5
    over_dds "$scenario" "$work/dds1" 1 --run learning &
    first=$!
    over_dds "$scenario" "$work/dds2" 2 --run no-learning
    wait "$first"
    same_hash "axis 1" "$work/local1/learning/metrics.json" "$work/dds1/learning/metrics.json"
    same_hash "axis 2" "$work/local2/no-learning/metrics.json" "$work/dds2/no-learning/metrics.json"
    wait "$echo_pid" || fail "ehlc echo of axis 2"
    lines=$(wc -l <"$work/echo")
    [ "$lines" -eq 200 ] || { fail "ehlc echo printed $lines samples of axis 2, not 200"; show "$work/echo"; }
    python3 - "$work/echo" <<'EOF' || fail "ehlc echo --actuator 2 printed another axis"
import json, sys
ids = {json.loads(line)["actuator_id"] for line in open(sys.argv[1])}
sys.exit(0 if ids == {2} else 1)
EOF
    ;;
  ddsperf)
    # ddsperf on the shipped loopback configuration, given to it explicitly.
    export CYCLONEDDS_URI_DDSPERF="file://$src/io/dds/loopback.xml"
    CYCLONEDDS_URI=$CYCLONEDDS_URI_DDSPERF ddsperf -D 20 -i "$domain" pong >"$work/pong" 2>&1 &
    CYCLONEDDS_URI=$CYCLONEDDS_URI_DDSPERF ddsperf -D 20 -i "$domain" ping 1000Hz >"$work/ping" 2>&1 &
    PLANT_ARGS=(--timing realtime --watchdog-periods 100)  # twice the default: a VM stall is not what this tests
    over_dds "$scenario" "$work/dds" 1 --run learning --timing realtime &
    nodes=$!
    # Both nodes have their endpoints once they say so (the run itself lasts 3 s more).
    for _ in $(seq 200); do
      grep -q "waiting for a controller" "$work/dds.plant.log" 2>/dev/null &&
        grep -q "^dds       controller of axis" "$work/dds.log" 2>/dev/null && break
      sleep 0.1
    done
    "$ehlc" topics --domain "$domain" --listen-ms 2000 >"$work/topics" 2>&1 || fail "ehlc topics"
    wait "$nodes"
    for want in ehlc_actuator_state ehlc_actuator_command ehlc_telemetry DDSPerfRDataKS; do
      grep -q "$want" "$work/topics" || fail "ehlc topics does not list $want"
    done
    participants=$(sed -n 's/^domain [0-9]*: \([0-9]*\) other participants.*/\1/p' "$work/topics")
    [ "${participants:-0}" -ge 4 ] || fail "ehlc topics saw ${participants:-0} participants, not the 2 nodes and 2 ddsperf"
    [ "$failures" -eq 0 ] || show "$work/topics"
    grep -q "rtt\|RTT\|mean" "$work/ping" || { fail "ddsperf ping measured nothing"; show "$work/ping"; }
    ;;
  exposure)
    # Both nodes say at their start when they run unsecured beyond loopback. The configuration is
    # the shipped loopback file with its interface named through a variable: Cyclone expands it to
    # lo (the test stays on loopback), ehlc cannot read it as loopback and so warns, as it would
    # of eth0 (the classification itself: tests/io/dds/exposure_test.cpp).
    sed 's/name="lo"/name="${EHLC_EXPOSURE_INTERFACE:-lo}"/' "$src/io/dds/loopback.xml" >"$work/cyclonedds.xml"
    export CYCLONEDDS_URI="file://$work/cyclonedds.xml"
    "$ehlc" echo ehlc_event --domain "$domain" --json --max-seconds 15 >"$work/events" 2>&1 &
    events=$!
    sleep 0.5
    over_dds "$scenario" "$work/dds" 1 --run learning
    kill -INT "$events"
    wait "$events"
    want='DDS Security is off and the domain is not confined to loopback (CYCLONEDDS_URI names the interface ${EHLC_EXPOSURE_INTERFACE:-lo})'
    for f in dds.log dds.plant.log events; do
      grep -qF "$want" "$work/$f" || { fail "$f does not warn of the unsecured interface"; show "$work/$f"; }
    done
    python3 - "$work/events" <<'EOF' || { fail "not both nodes' warnings as events"; show "$work/events"; }
import json, sys
warned = {e["role"] for e in map(json.loads, open(sys.argv[1]))
          if e["kind"] == "EVENT_WARNING" and "DDS Security is off" in e["text"]}
print(f"warning events from roles {sorted(warned)}")
sys.exit(0 if len(warned) == 2 else 1)
EOF
    unset CYCLONEDDS_URI
    over_dds "$scenario" "$work/quiet" 1 --run learning
    grep -q "DDS Security is off" "$work/quiet.log" "$work/quiet.plant.log" && fail "a warning on the loopback default"
    ;;
  refusals)
    "$ehlc" plant-node "$scenario" --time-scale 0.5 --domain "$domain" --max-seconds $limit >"$work/p1" 2>&1 &
    plant=$!
    if "$ehlc" run "$scenario" --dds --domain "$domain" --max-seconds $limit --out "$work/r1" --no-plots >"$work/c1" 2>&1; then
      fail "the controller ran against a plant with another time scale"
    fi
    wait "$plant" && fail "the plant node served a run at another time scale"
    for f in c1 p1; do
      for want in "refused" "time_scale (controller 1, plant 0.5)" "ticks (controller 3000, plant 1500)"; do
        grep -qF "$want" "$work/$f" || { fail "$f does not say '$want'"; show "$work/$f"; }
      done
    done
    # The plant dies mid-run: the controller ends the run after its peer timeout, non-zero.
    "$ehlc" plant-node "$scenario" --timing realtime --domain "$domain" --max-seconds $limit >"$work/p2" 2>&1 &
    plant=$!
    (sleep 1.5; kill -9 "$plant") &
    if "$ehlc" run "$scenario" --dds --timing realtime --run learning --peer-timeout 1 --domain "$domain" \
         --max-seconds $limit --out "$work/r2" --no-plots >"$work/c2" 2>&1; then
      fail "the controller of a dead plant exited 0"
    fi
    grep -q "ended after [0-9]* of 3000 ticks" "$work/c2" || { fail "the controller did not say when its run ended"; show "$work/c2"; }
    wait
    # The controller dies mid-run: the real-time plant holds and says so.
    "$ehlc" plant-node "$scenario" --timing realtime --watchdog-periods 20 --domain "$domain" --max-seconds 20 \
      >"$work/p3" 2>&1 &
    plant=$!
    "$ehlc" run "$scenario" --dds --timing realtime --run learning --domain "$domain" --max-seconds $limit \
      --out "$work/r3" --no-plots >"$work/c3" 2>&1 &
    controller=$!
    sleep 2.5
    kill -9 "$controller"
    wait "$plant"
    grep -q "1 watchdog holds" "$work/p3" || { fail "the plant node did not hold when its controller died"; show "$work/p3"; }
    # The controller stalls (SIGSTOP, as a loaded machine may) past the plant's watchdog: the
    # plant holds, and the controller, resumed, reads DRIVE_HELD and trips (exit 4) rather than
    # commanding a drive that ignores it to the end of the run.
    "$ehlc" plant-node "$scenario" --timing realtime --watchdog-periods 20 --domain "$domain" --max-seconds 20 \
      >"$work/p4" 2>&1 &
    plant=$!
    "$ehlc" run "$scenario" --dds --timing realtime --run learning --domain "$domain" --max-seconds $limit \
      --out "$work/r4" --no-plots >"$work/c4" 2>&1 &
    controller=$!
    wait_for "$work/p4" "run 'learning' (1 of 1)" || fail "the plant node never started the run"
    sleep 1
    kill -STOP "$controller"
    sleep 0.5
    kill -CONT "$controller"
    wait "$controller"
    rc=$?
    wait "$plant"
    [ "$rc" -eq 4 ] || fail "the controller of a held drive exited $rc, not 4"
    grep -q "faulted (drive held)" "$work/c4" || { fail "the controller did not trip on the held drive"; show "$work/c4"; }
    grep -q "1 watchdog holds" "$work/p4" || { fail "the plant node did not hold its stalled controller"; show "$work/p4"; }
    ;;
  kill)
    # The controller killed (SIGKILL) while the plant lifts +60 kg: the plant's command watchdog
    # closes the load-holding valve; the piston moves less than 1 mm in the 30 s after. 100
    # periods, twice the default: a VM stall of the machine is not what this tests (with the I/O
    # thread that polled, this VM held back the commands for 100 ms now and then, and 200 were
    # needed; issue 30).
    hold="$src/tests/io/nodes/scenarios/hold-60kg.toml"
    "$ehlc" plant-node "$hold" --timing realtime --watchdog-periods 100 --domain "$domain" --max-seconds 48 \
      >"$work/p4" 2>&1 &
    plant=$!
    "$ehlc" run "$hold" --dds --timing realtime --domain "$domain" --max-seconds $limit --out "$work/r4" \
      --no-plots >"$work/c4" 2>&1 &
    controller=$!
    for _ in $(seq 100); do grep -q "^plant     run 'run' (1 of 1)" "$work/p4" 2>/dev/null && break; sleep 0.1; done
    sleep 2
    kill -9 "$controller"
    wait "$plant" || { fail "the plant node of the killed controller"; show "$work/p4"; }
    line=$(grep "watchdog hold from step" "$work/p4")
    python3 - "$line" <<'EOF' || { fail "the +60 kg load was not held when its controller died"; show "$work/p4"; }
import re, sys
m = re.search(r"moved (-?[0-9.]+) mm in ([0-9.]+) s, valve (\w+)", sys.argv[1])
moved, seconds, valve = float(m.group(1)), float(m.group(2)), m.group(3)
print(f"controller killed: the plant's valve {valve}, the piston moved {moved:.3f} mm in {seconds:.1f} s")
sys.exit(0 if valve == "closed" and seconds >= 30 and abs(moved) < 1.0 else 1)
EOF
    ;;
  enable)
    s="$src/tests/io/nodes/scenarios/enable-after-trip.toml"
    "$ehlc" run "$s" --dds --timing realtime --enable request --peer-timeout 2 --domain "$domain" --max-seconds $limit \
      --out "$work/r5" --no-plots >"$work/c5" 2>&1 &
    controller=$!
    "$ehlc" plant-node "$s" --timing realtime --watchdog-periods 100 --domain "$domain" --max-seconds $limit \
      >"$work/p5" 2>&1 &  # twice the default: a VM stall would hold it before the kill this case is about
    plant=$!
    wait_for "$work/c5" "disabled: waiting for an enable.*run 'tripped' waits" || fail "the controller did not wait for an enable"
    sleep 1
    grep -q "^plant     run" "$work/p5" && fail "a run started before the enable"
    "$ehlc" axis enable --domain "$domain" >"$work/a1" 2>&1 || { fail "the first enable"; show "$work/a1"; }
    grep -q "accepted: disabled -> enabling" "$work/a1" || { fail "the enable's answer"; show "$work/a1"; }
    wait_for "$work/p5" "^plant     run 'tripped' (1 of 2)" || fail "the enabled run did not start"
    sleep 1.5
    kill -9 "$plant"
    wait "$plant" 2>/dev/null
    wait_for "$work/c5" "faulted (sensor stale).*run 'after-reset' waits" || { fail "the controller did not stay faulted"; show "$work/c5"; }
    # Within its watchdog time: the trip says how long the sensor had been stale (ms), at most
    # the scenario's sensor_timeout_s (0.1 s, twice the default) and two periods.
    trip=$(grep -m1 "trip: sensor stale" "$work/c5")
    echo "the plant killed: $trip"
    python3 -c "import re,sys; v=float(re.search(r'sensor stale \(([-0-9.e+]+)\)', sys.argv[1]).group(1)); sys.exit(0 if 100 <= v <= 102 else 1)" "$trip" ||
      { fail "no sensor-stale trip within 0.1 s of the last state"; show "$work/c5"; }
    # The plant comes back: nothing starts on its own, and an enable is refused until a reset.
    "$ehlc" plant-node "$s" --timing realtime --domain "$domain" --max-seconds $limit >"$work/p6" 2>&1 &
    plant=$!
    wait_for "$work/p6" "waiting for a controller" || fail "the second plant node did not start"
    sleep 3
    grep -q "^plant     run" "$work/p6" && fail "a run started again after the trip, without a reset and an enable"
    "$ehlc" axis enable --domain "$domain" >"$work/a2" 2>&1
    rc=$?
    [ "$rc" -eq 5 ] || fail "an enable of the faulted axis exited $rc, not 5 (refused)"
    grep -q "refused: the axis is faulted (sensor stale); reset first" "$work/a2" || { fail "the refusal"; show "$work/a2"; }
    grep -q "^plant     run" "$work/p6" && fail "a refused enable started a run"
    "$ehlc" axis reset --domain "$domain" >"$work/a3" 2>&1 || { fail "the reset"; show "$work/a3"; }
    grep -q "accepted: faulted -> disabled" "$work/a3" || { fail "the reset's answer"; show "$work/a3"; }
    sleep 1
    grep -q "^plant     run" "$work/p6" && fail "a reset started a run"
    "$ehlc" axis enable --domain "$domain" >"$work/a4" 2>&1 || { fail "the enable after the reset"; show "$work/a4"; }
    wait "$controller"
    rc=$?
    [ "$rc" -eq 4 ] || { fail "the controller exited $rc, not 4 (a run tripped)"; show "$work/c5"; }
    wait "$plant" || { fail "the second plant node"; show "$work/p6"; }
    grep -q "^plant     run 'after-reset' (2 of 2)" "$work/p6" || { fail "the run after the reset"; show "$work/p6"; }
    # The run after the reset, against the restarted plant (its sequence numbers from 0 again),
    # ends done: the controller resynchronised, not tripped.
    cause=$(json "$work/r5/after-reset/metrics.json" "d.get('stop', {}).get('cause', 'done')")  # no "stop": done
    [ "$cause" = "done" ] || { fail "the run after the reset did not end done: $cause"; show "$work/c5" "$work/p6"; }
    cat "$work/a1" "$work/a2" "$work/a3" "$work/a4"
    ;;
  loss)
    s="$src/tests/io/nodes/scenarios/state-loss.toml"
    PLANT_ARGS=(--timing realtime --watchdog-periods 100 --latency-out "$work/whole-round-trip.json")
    over_dds "$s" "$work/whole" 1 --timing realtime
    # The plant's round trips, each ended at the command's delivery as its listener stamped it
    # (io/nodes/src/plant_arrivals.h); a command its loop took before the listener ran has none.
    python3 - "$work/whole-round-trip.json" <<'EOF' || { fail "the plant's round trips"; show "$work/whole-round-trip.json" "$work/whole.plant.log"; }
import json, sys
r = json.load(open(sys.argv[1]))
print(f"round trips {r['count']}, p50 {r['p50_ns'] / 1e3:.1f} us; {r['loop_wake_count']} commands stamped at "
      f"their delivery, the loop {r['loop_wake_p50_ns'] / 1e3:.1f} us after it at p50")
sys.exit(0 if r["count"] > 1000 and 0 < r["loop_wake_count"] and r["p50_ns"] > 0 else 1)
EOF
    PLANT_ARGS=(--timing realtime --watchdog-periods 100)
    lossy="file://$src/io/dds/loopback.xml,<Internal><Test><XmitLossiness>100</XmitLossiness></Test></Internal>"
    PLANT_ENV=("CYCLONEDDS_URI=$lossy")
    over_dds "$s" "$work/lossy" 1 --timing realtime
    python3 - "$work/whole/learning/metrics.json" "$work/lossy/learning/metrics.json" <<'EOF' || { fail "10 % of the states lost"; show "$work/lossy.log" "$work/lossy.plant.log"; }
import json, sys
whole, lossy = (json.load(open(p)) for p in sys.argv[1:3])
a, b = whole["rms_error_last_periods_percent"], lossy["rms_error_last_periods_percent"]
sent = lossy["dds"]["states"] + lossy["dds"]["states_lost"]
lost = 100.0 * lossy["dds"]["states_lost"] / sent
print(f"states lost: {lossy['dds']['states_lost']} of {sent} ({lost:.1f} %; without loss "
      f"{whole['dds']['states_lost']}); sensor misses {lossy['sensor_misses']} (without loss {whole['sensor_misses']})")
print(f"settled RMS error: {b:.3f} % with 10 % of the states lost, {a:.3f} % without ({b / a:.2f}x)")
ok = 8.0 <= lost <= 12.0 and b <= 1.2 * a
sys.exit(0 if ok else 1)
EOF
    for log in "$work/whole.log" "$work/lossy.log"; do
      grep -q "trip:" "$log" && { fail "a run tripped: $log"; show "$log"; }
    done
    ;;
  stall)
    # The plant stopped for 150 ms, three times: longer than the other cases' sensor timeout
    # (0.1 s) and watchdog (100 periods), so this one's are twice the stall, 0.3 s and 300
    # periods. A plant stopped longer than its watchdog holds on its resumption, rightly: its
    # loop runs before its receive thread has delivered the commands queued meanwhile (seen
    # with 100 periods: a hold at the second stall).
    s="$work/stall.toml"
    sed 's/^sensor_timeout_s = .*/sensor_timeout_s = 0.3/' "$src/tests/io/nodes/scenarios/state-loss.toml" >"$s"
    "$ehlc" plant-node "$s" --timing realtime --watchdog-periods 300 --domain "$domain" --max-seconds $limit \
      >"$work/p7" 2>&1 &
    plant=$!
    "$ehlc" run "$s" --dds --timing realtime --domain "$domain" --max-seconds $limit --out "$work/r7" --no-plots \
      >"$work/c7" 2>&1 &
    controller=$!
    wait_for "$work/p7" "^plant     run 'learning' (1 of 1)" || fail "the run did not start"
    for _ in 1 2 3; do
      sleep 2.5
      kill -STOP "$plant"
      sleep 0.15
      kill -CONT "$plant"
    done
    wait "$controller" || { fail "the controller of the stalled plant exited $?"; show "$work/c7" "$work/p7"; }
    wait "$plant" || { fail "the stalled plant node"; show "$work/p7"; }
    line=$(grep "^plant     run 'learning': " "$work/p7")
    echo "three stalls of 150 ms: $line"
    python3 - "$line" <<'EOF' || { fail "commands lost behind a stall of the plant"; show "$work/p7" "$work/c7"; }
import re, sys
m = re.search(r"(\d+) commands \((\d+) lost by sequence number; (\d+) passed over for a newer one\), (\d+) watchdog", sys.argv[1])
taken, lost, over, holds = (int(g) for g in m.groups())
sys.exit(0 if taken > 10000 and lost == 0 and over >= 300 and holds == 0 else 1)
EOF
    grep -q "trip:" "$work/c7" && { fail "the run tripped"; show "$work/c7"; }
    # The plant's longest wait for a command is a stall's, ended by commands written during it: the
    # first of them written about a period after the last before the stall, on the controller's
    # clock (they queued for the stopped plant; the rest of the queue may come in the next takes,
    # as the plant's receive thread delivers it). The span of their writing ("over") is the gap's,
    # give or take a period: the plant takes commands once a step, so the last one before the stall
    # may have waited most of a period for its take (the clean-clone CI of a3d6c80: written over
    # 168.535 ms, at a gap of 168.512 ms between the takes).
    gaps=$(grep "^plant     longest gaps between commands: " "$work/p7")
    echo "$gaps"
    python3 - "$gaps" <<'EOF' || { fail "the longest gap between commands is not a stall's"; show "$work/p7"; }
import re, sys
m = re.search(r"commands: ([0-9.]+) ms at [0-9.]+ s \((\d+) commands to sequence \d+, the first written ([-0-9.]+) ms "
              r"after the last before, over ([-0-9.]+) ms", sys.argv[1])
gap, count, after, over = float(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4))
sys.exit(0 if gap >= 140 and count >= 1 and 0 <= after <= 20 and 0 <= over < gap + 1.0 else 1)
EOF
    ;;
  *) unknown_case "$case" ;;
esac

finish "dds nodes ($case): all checks passed"
