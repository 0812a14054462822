#!/usr/bin/env bash
# `ehlc record` end to end: a plant node, `ehlc run --dds` and `ehlc record`, three processes on
# a domain of their own, the default scenario's `learning` run at --time-scale 0.02.
#   stepped   the recording's telemetry.csv, figure.json and metrics.json (the run's and the
#             scenario's) are the offline run's byte for byte, but for the "recording" key that
#             only the recording has; every tick is recorded. Then `ehlc results --from` on the
#             recording and on the offline run's directory (the same run rows), and `ehlc plot`
#             on the recording (skipped without python3-matplotlib).
#   realtime  against a real-time plant with --telemetry-every 10: every tenth tick, no gap.
# Usage: record_test.sh CASE EHLC_BINARY DOMAIN SOURCE_DIR. Every process has --max-seconds and
# is killed when this script ends.
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, json, finish (tests/lib.sh)
on_exit kill_jobs
case=$1
ehlc=$2
domain=$3
src=$4
limit=40
scale=0.02

# same_json_but_recording A B: A's text with its "recording" keys cut out is B's.
same_json_but_recording() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import difflib, re, sys

def without(path, keys=("recording", "dds")):
    out, closing = [], None
    for line in open(path).read().split("\n"):
        if closing is not None:
            if line.startswith(closing):
                closing = None
            continue
        m = re.match(r'^(\s*)"([a-z_]+)": (.*)$', line)
        if m and m.group(2) in keys:
            if m.group(3).endswith(("{", "[")):
                closing = m.group(1) + ("}" if m.group(3).endswith("{") else "]")
            continue
        out.append(line)
    for i in range(len(out) - 1):  # a key cut last leaves a comma before the closing bracket
        if out[i].endswith(",") and out[i + 1].lstrip().startswith(("}", "]")):
            out[i] = out[i][:-1]
    return out

a, b = without(sys.argv[1]), without(sys.argv[2])
if a != b:
    diff = list(difflib.unified_diff(a, b, sys.argv[1], sys.argv[2], lineterm=""))
    sys.stdout.writelines(l + "\n" for l in diff[:40])
    sys.exit(1)
PY
}

# record TIMING [CONTROLLER ARGS...]: a plant node, the recorder (ready before the controller
# starts) and the controller of the `learning` run; waits for all three.
# The scenario of both nodes: the embedded default unless SCENARIO names a file; PLANT_ARGS, more
# of the plant node's.
SCENARIO=
PLANT_ARGS=()
record() {
  local timing=$1; shift
  local plant_scenario=(--default-scenario) run_scenario=()
  [ -n "$SCENARIO" ] && plant_scenario=("$SCENARIO") && run_scenario=("$SCENARIO")
  "$ehlc" plant-node "${plant_scenario[@]}" "${PLANT_ARGS[@]}" --time-scale $scale --timing "$timing" --domain "$domain" \
    --max-seconds $limit >"$work/plant.log" 2>&1 &
  local plant=$!
  "$ehlc" record --out "$work/rec" --domain "$domain" --max-seconds $limit --no-plots >"$work/record.log" 2>&1 &
  local recorder=$!
  for _ in $(seq 100); do grep -q "^record    axis 1" "$work/record.log" && break; sleep 0.1; done
  "$ehlc" run "${run_scenario[@]}" --dds --domain "$domain" --timing "$timing" --run learning --time-scale $scale --out "$work/dds" \
    --no-plots --max-seconds $limit "$@" >"$work/dds.log" 2>&1 || { fail "the controller ($timing)"; show "$work/dds.log"; }
  wait "$recorder" || { fail "ehlc record ($timing) exited $?"; show "$work/record.log"; }
  wait "$plant" || { fail "the plant node ($timing)"; show "$work/plant.log"; }
}

# recorded KEY: the recording's "recording" KEY of the learning run.
recorded() { json "$work/rec/learning/metrics.json" "d['recording']['$1']"; }

case "$case" in
  stepped)
    "$ehlc" run --run learning --time-scale $scale --out "$work/offline" --no-plots >"$work/offline.log" 2>&1 ||
      { fail "the offline run"; show "$work/offline.log"; }
    record stepped
    for f in learning/telemetry.csv learning/figure.json; do
      cmp -s "$work/offline/$f" "$work/rec/$f" || fail "$f: the recording's differs from the offline run's"
    done
    for f in learning/metrics.json metrics.json; do
      same_json_but_recording "$work/rec/$f" "$work/offline/$f" || fail "$f: the recording's differs from the offline run's"
    done
    [ "$(recorded samples)/$(recorded expected)/$(recorded gaps)/$(recorded stride)" = "3000/3000/0/1" ] ||
      { fail "the recording is not every tick of 3000"; show "$work/record.log"; }
    grep -q "command hash $(json "$work/offline/learning/metrics.json" "d['command_hash']") (every tick received)" \
      "$work/record.log" || { fail "the recorder did not report the offline run's command hash"; show "$work/record.log"; }

    for dir in rec offline; do
      "$ehlc" results --from "$work/$dir" >"$work/table.$dir" 2>&1 || { fail "results --from $dir"; show "$work/table.$dir"; }
      grep -q "^## Targets" "$work/table.$dir" || { fail "results --from $dir printed no table"; show "$work/table.$dir"; }
      grep "^| learning" "$work/table.$dir" >"$work/rows.$dir"
    done
    [ -s "$work/rows.rec" ] || fail "results --from: no row of the learning run"
    cmp -s "$work/rows.rec" "$work/rows.offline" || fail "results --from: the recording's row differs from the offline run's"
    if "$ehlc" results --from "$work/rec/learning" >"$work/out" 2>&1; then
      fail "results --from a folder without a scenario's metrics.json succeeded"
    else
      grep -qF "no scenario's metrics.json in" "$work/out" || { fail "results --from a run's folder"; cat "$work/out"; }
    fi

    if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
      "$ehlc" plot "$work/rec" >"$work/out" 2>&1 || { fail "ehlc plot"; cat "$work/out"; }
      [ -s "$work/rec/learning/figure.png" ] || fail "ehlc plot drew no learning/figure.png"
    else
      echo "skipped: ehlc plot (python3-matplotlib is missing)"
    fi
    if "$ehlc" plot "$work/rec/learning" >"$work/out" 2>&1; then
      fail "ehlc plot of a folder without runs succeeded"
    else
      grep -qF "has a figure.json" "$work/out" || { fail "ehlc plot of a folder without runs"; cat "$work/out"; }
    fi
    ;;
  realtime)
    # The default scenario with the sensor timeout and the plant's command watchdog at twice the
    # defaults (0.1 s, 100 periods): a stall of the VM is not what this tests (dds.Nodes.refusals
    # and enable test the trips). Until issue 30 they were 0.5 s and 500 periods: the I/O thread
    # that polled held the plant's receive thread off its CPU for 100 ms now and then. The
    # overrun trip off, as in the DDS test scenarios (tests/io/nodes/scenarios): a clean-clone CI
    # run of 6e260c4, this test alone (RUN_SERIAL) at normal scheduling, missed 33 deadlines in
    # 1.5 s and tripped on 5 in a row, a stop this test does not ask about
    # (AxisSafety.ConsecutiveOverrunsTripAControlledStop does).
    PLANT_ARGS=(--watchdog-periods 100)
    SCENARIO="$work/default-0.1s.toml"
    { cat "$src/scenarios/fig23-25-incomplete-sine.toml"
      printf '\n[safety]\nsensor_timeout_s = 0.1\noverruns_trip = 100000\n'; } >"$SCENARIO"
    record realtime --telemetry-every 10
    # Every 10th tick, none lost; a tick the controller skipped after an overrun is no sample.
    [ "$(recorded expected)/$(recorded lost)/$(recorded stride)" = "300/0/10" ] &&
      [ "$(($(recorded samples) + $(recorded skipped)))" = 300 ] ||
      { fail "the real-time recording is not every 10th tick of 3000 without a loss"; show "$work/record.log" "$work/dds.log"; }
    [ "$(json "$work/rec/learning/metrics.json" "d['command_hash']")" = "None" ] ||
      fail "a recording of every 10th tick has a command hash"
    [ "$(json "$work/rec/learning/metrics.json" "d['runtime']")" = "realtime" ] || fail "the runtime is not named realtime"
    [ "$(wc -l <"$work/rec/learning/telemetry.csv")" -eq 301 ] || fail "telemetry.csv should have 300 rows"
    ;;
  *) unknown_case "$case" ;;
esac

finish "record $case: all checks passed"
