#!/usr/bin/env bash
# SIGINT, SIGTERM, SIGHUP and SIGQUIT during real-time runs: the signal-handling thread asks the
# axis for its orderly stop, which goes through its three stages (the controlled stop, the
# closed-loop hold, the load-holding valve) and ends disabled; the exit code is 3 (stopped on
# request), the stop is told on the terminal, in the telemetry (the CSV's state column) and in
# metrics.json. SIGPIPE is ignored: the run goes on to its end.
# Usage: signal_test.sh EHLC_BINARY SOURCE_DIR
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
on_exit kill_jobs
ehlc=$1
src=$2
show_lines=30

# control_signalled NAME SECONDS SIGNAL AFTER: `ehlc control` in real time for SECONDS, its
# telemetry in $work/NAME.csv and its output in $work/NAME.log, sent SIGNAL AFTER seconds in;
# sets rc to its exit code.
control_signalled() {
  "$ehlc" control --mode realtime --seconds "$2" --csv "$work/$1.csv" >"$work/$1.log" 2>&1 &
  local pid=$!
  sleep "$4"
  kill -"$3" "$pid"
  wait "$pid"
  rc=$?
}

# `ehlc control` in real time, SIGINT after 1.5 s of a 10 s run: the 0.1 Hz sine's piston then
# moves at 60 % of its peak speed, so the stop goes through its ramp. (At 2.5 s, the sine's peak,
# the piston is at standstill and the stop holds at once, skipping the stage this test looks for.)
control_signalled control 10 INT 1.5
[ "$rc" -eq 3 ] || fail "ehlc control exited $rc after SIGINT, not 3 (stopped on request)"
for want in "running -> stopping (stop requested)" "stopping -> holding (stop requested)" \
            "holding -> braking (stop requested)" "braking -> disabled (stop requested)" \
            "stop        disabled (stop requested)" "stopped     on SIGINT"; do
  grep -qF "$want" "$work/control.log" || fail "ehlc control did not print '$want'"
done
# The telemetry: the states in order, once each, the commands after the hold not kRun (mode 0),
# the last one the valve (mode 2) at zero speed.
python3 - "$work/control.csv" <<'PY' || { fail "the telemetry of the stop"; show "$work/control.log"; }
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
states = [r["state"] for r in rows]
order = [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
print("states in the telemetry:", " -> ".join(f"{s} ({states.count(s)} ticks)" for s in order))
ok = order == ["running", "stopping", "holding", "braking", "disabled"]
held = [r for r in rows if r["state"] in ("holding", "braking", "disabled")]
ok = ok and all(r["mode"] != "0" for r in held)
last = rows[-1]
ok = ok and last["mode"] == "2" and float(last["omega_ref_rad_s"]) == 0.0
sys.exit(0 if ok else 1)
PY
grep -A12 "^event" "$work/control.log" | head -12

# SIGHUP and SIGQUIT (a closed terminal, a Ctrl-backslash) end the run as SIGINT does: the orderly
# stop, exit 3, the telemetry written whole, not a death by the signal's default action.
for sig in HUP QUIT; do
  control_signalled "$sig" 10 "$sig" 1.5
  [ "$rc" -eq 3 ] || { fail "ehlc control exited $rc after SIG$sig, not 3 (stopped on request)"; show "$work/$sig.log"; }
  for want in "running -> stopping (stop requested)" "braking -> disabled (stop requested)" "stopped     on SIG$sig"; do
    grep -qF "$want" "$work/$sig.log" || { fail "ehlc control did not print '$want' after SIG$sig"; show "$work/$sig.log"; }
  done
  tail -1 "$work/$sig.csv" | grep -q ",disabled," || fail "SIG$sig: the telemetry does not end disabled"
done

# SIGPIPE is ignored: sent mid-run, and from a reader that goes away (`| head -1`), the run goes
# on to its end (a write to the closed pipe fails; the axis does not notice).
control_signalled pipe 3 PIPE 1
[ "$rc" -eq 0 ] || { fail "ehlc control exited $rc after SIGPIPE, not 0 (run to its end)"; show "$work/pipe.log"; }
grep -q "stop        disabled (done)" "$work/pipe.log" || { fail "SIGPIPE: the run did not end done"; show "$work/pipe.log"; }
"$ehlc" control --mode realtime --seconds 3 --csv "$work/head.csv" 2>"$work/head.err" | head -1 >"$work/head.log"
rc=${PIPESTATUS[0]}
[ "$rc" -ne 141 ] || fail "ehlc control died of SIGPIPE when its reader went away (exit 141)"
python3 - "$work/head.csv" <<'PY' || fail "a closed stdout cut the run short"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
print(f"with stdout closed: {len(rows)} telemetry rows, the last {rows[-1]['state']}")
sys.exit(0 if len(rows) >= 3000 and rows[-1]["state"] == "disabled" else 1)
PY

# `ehlc run --realtime`, SIGTERM: the same stop, in metrics.json, and the runs after it not run.
"$ehlc" run "$src/scenarios/dds/first-run.toml" --realtime --out "$work/run" --no-plots >"$work/run.log" 2>&1 &
pid=$!
# Its training (about 1 s quiet, more on a loaded machine) ends with the rules line (ehlc's
# output is line-buffered, into a file too); then 2 s of its 30 s real-time run.
for _ in $(seq 300); do grep -q "rules extracted" "$work/run.log" 2>/dev/null && break; sleep 0.1; done
sleep 2
kill -TERM "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 3 ] || { fail "ehlc run exited $rc after SIGTERM, not 3"; show "$work/run.log"; }
grep -q "stopped   on SIGTERM" "$work/run.log" || { fail "ehlc run did not say it stopped on SIGTERM"; show "$work/run.log"; }
metrics=$(ls "$work"/run/*/metrics.json 2>/dev/null | head -1)
if [ -z "$metrics" ]; then
  fail "no metrics.json of the stopped run"; show "$work/run.log"
else
  python3 - "$metrics" <<'PY' || { fail "metrics.json's stop"; cat "$metrics"; }
import json, sys
stop = json.load(open(sys.argv[1]))["stop"]
print("metrics.json stop:", json.dumps(stop))
sys.exit(0 if stop["cause"] == "stop requested" and stop["final_state"] == "disabled"
         and stop["stop_tick"] <= stop["hold_tick"] < stop["brake_tick"] <= stop["last_tick"] else 1)  # at standstill the hold comes at once
PY
fi

finish "signals: all checks passed"
