#!/usr/bin/env bash
# `ehlc serve` over DDS (io/service): a plant node in service mode and the service, stepped,
# on a domain of their own, the operator's requests and setpoints from `ehlc axis` and
# `ehlc setpoint`, each stamped with its tick so that the segments are deterministic.
#   hour      a simulated hour on a 10 ms loop (tests/io/service/scenarios/service-hour.toml):
#             enable; four setpoints from the topic, a stop at 20 min (segment 1); enable; a
#             setpoint, then one beyond the drive's window at 15 min: a trip (segment 2); an
#             enable refused; reset; enable; three setpoints, a stop at 25 min (segment 3);
#             SIGTERM (exit 3). Each transition as docs/deploy.md says, every setpoint taken
#             before its tick, the hour's ticks all run, the model carried across the segments
#             (each starts from the version the last ended with) and checkpointed (3 files);
#             then the whole hour again: every segment's command hash the same.
#   restart   checkpoints every 0.2 s; enable; the service killed (SIGKILL) mid-segment; started
#             again it resumes from the newest checkpoint (named), waits disabled, and the next
#             segment starts from the learnt model; the plant node, held, waits for it.
# Usage: serve_test.sh CASE EHLC_BINARY DOMAIN SOURCE_DIR.
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, json, finish (tests/lib.sh)
on_exit kill_jobs
case=$1
ehlc=$2
domain=$3
src=$4
limit=120
scale=0.1  # the training stage's durations (the served run's model), not the segments'
show_lines=+1

# The scenario both nodes run: the embedded default, or the hour's (its file for both).
plant_scenario=(--default-scenario)
serve_scenario=()

# start_nodes LOG_TAG [SERVE ARGS...]: the plant node (service mode, the drive file) and the
# service, both on $domain; waits until the service says its plant is there.
start_nodes() {
  local tag=$1; shift
  "$ehlc" plant-node "${plant_scenario[@]}" --service --timing stepped --time-scale $scale --domain "$domain" \
    --drive "$work/drive.toml" --peer-timeout 2 --max-seconds $limit >"$work/plant-$tag.log" 2>&1 &
  plant=$!
  start_service "$tag" "$@"
}

# start_service LOG_TAG [SERVE ARGS...]
start_service() {
  local tag=$1; shift
  "$ehlc" serve "${serve_scenario[@]}" --run learning --timing stepped --time-scale $scale --domain "$domain" --state-dir "$work/state-$tag" \
    --max-seconds $limit "$@" >"$work/serve-$tag.log" 2>&1 &
  service=$!
  wait_for "$work/serve-$tag.log" "^axis      disabled: waiting for an enable" || { fail "the service did not wait for an enable"; show "$work/serve-$tag.log"; }
}

# wait_for FILE PATTERN [TENTHS]: until FILE has a line matching PATTERN, TENTHS of a second at
# most (600: a minute).
wait_for() {
  for _ in $(seq "${3:-600}"); do
    grep -q "$2" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  return 1
}

axis() { "$ehlc" axis "$@" --domain "$domain" >>"$work/operator.log" 2>&1; }
setpoint() { "$ehlc" setpoint "$@" --domain "$domain" >>"$work/operator.log" 2>&1; }

printf '[drive]\nposition_max_m = 0.200\n' >"$work/drive.toml"

# hour TAG: the hour's script (10 ms ticks: 6000 a minute); the segments' lines in
# $work/segments-TAG. Each segment's setpoints are sent once it is enabled, each acknowledged
# before the next; the first is due 6 simulated minutes in (36000 ticks, several seconds here).
hour() {
  local tag=$1 log
  start_nodes "$tag"
  log="$work/serve-$tag.log"
  axis enable || fail "enable 1"
  for sp in 0.15@36000 0.10@54000 0.14@72000 0.09@96000; do setpoint "${sp%@*}" --at-tick "${sp#*@}" || fail "setpoint $sp"; done
  axis stop --at-tick 120000 || fail "stop 1"
  wait_for "$log" "^service   segment 1 ended" 3000 || { fail "segment 1 did not end"; show "$log"; }
  axis enable || fail "enable 2"
  for sp in 0.12@36000 0.23@90000; do setpoint "${sp%@*}" --at-tick "${sp#*@}" || fail "setpoint $sp"; done
  wait_for "$log" "^service   segment 2 ended" 3000 || { fail "segment 2 did not end"; show "$log"; }
  local refused=0
  axis enable || refused=$?
  [ "$refused" = 5 ] || fail "an enable while faulted exited $refused, not 5 (refused)"
  axis reset || fail "reset"
  axis enable || fail "enable 3"
  for sp in 0.13@36000 0.08@60000 0.16@96000; do setpoint "${sp%@*}" --at-tick "${sp#*@}" || fail "setpoint $sp"; done
  axis stop --at-tick 150000 || fail "stop 3"
  wait_for "$log" "^service   segment 3 ended" 3000 || { fail "segment 3 did not end"; show "$log"; }
  kill -TERM "$service"
  local rc=0
  wait "$service" || rc=$?
  [ "$rc" = 3 ] || { fail "the service exited $rc on SIGTERM, not 3 (stopped)"; show "$log"; }
  grep "^service   segment" "$log" | grep "ended" >"$work/segments-$tag"
  kill -TERM "$plant" 2>/dev/null
  wait "$plant" 2>/dev/null
}

# hash_of N TAG: segment N's command hash.
hash_of() { sed -n "${1}p" "$work/segments-$2" | sed 's/.*command hash //'; }
# version_after N TAG: the model version segment N ended with.
version_after() { sed -n "${1}p" "$work/segments-$2" | sed 's/.*model version \([0-9]*\) .*/\1/'; }

case "$case" in
  hour)
    plant_scenario=("$src/tests/io/service/scenarios/service-hour.toml")
    serve_scenario=("$src/tests/io/service/scenarios/service-hour.toml")
    limit=600
    hour one
    log="$work/serve-one.log"
    [ "$(wc -l <"$work/segments-one")" = 3 ] || { fail "not 3 segments"; show "$log"; }
    grep -q "^service   segment 1 ended after 1200[0-9][0-9] ticks .*: disabled (stop requested): stop from tick 120000 " "$log" ||
      fail "segment 1 did not stop at tick 120000 (20 min)"
    grep -q "^service   segment 2 ended after 90[0-9][0-9][0-9] ticks .*: faulted (drive held)" "$log" ||
      fail "segment 2 did not trip on the drive's hold at tick 90000 (15 min)"
    grep -q "^service   segment 3 ended after 1500[0-9][0-9] ticks .*: disabled (stop requested): stop from tick 150000 " "$log" ||
      fail "segment 3 did not stop at tick 150000 (25 min)"
    grep -q "refused: the axis is faulted (drive held); reset first" "$work/operator.log" || { fail "the refused enable"; show "$work/operator.log"; }
    grep -q "faulted -> disabled" "$work/operator.log" || fail "the reset's answer"
    grep -q "^service   ended on SIGTERM" "$log" || fail "the service's end on SIGTERM"
    # Every setpoint from the topic taken, none after its tick: 4, 2 and 3 of them, segment by segment.
    taken=$(sed -n "s/^dds       run '[^']*': \([0-9]*\) setpoints from ehlc_setpoint, 0 after their tick.*/\1/p" "$log" | paste -sd' ')
    [ "$taken" = "4 2 3" ] || { fail "the segments took setpoints '$taken' in time, not '4 2 3'"; grep "setpoints from" "$log"; }
    seconds=$(sed 's/.* ticks (\([0-9.]*\) s).*/\1/' "$work/segments-one" | awk '{ s += $1 } END { print s }')
    for n in 2 3; do
      grep -q "^service   segment $n starts from model version $(version_after $((n - 1)) one) " "$log" ||
        fail "segment $n did not start from segment $((n - 1))'s model (version $(version_after $((n - 1)) one))"
    done
    [ "$(version_after 3 one)" -gt "$(version_after 1 one)" ] || fail "no learning across the segments"
    [ "$(find "$work/state-one" -name 'checkpoint-*.ehlc' | wc -l)" = 3 ] || fail "not 3 checkpoints"
    : >"$work/operator.log"
    hour two
    for n in 1 2 3; do
      [ -n "$(hash_of $n one)" ] && [ "$(hash_of $n one)" = "$(hash_of $n two)" ] ||
        fail "segment $n's command hash differs: $(hash_of $n one) and $(hash_of $n two)"
    done
    echo "the hour: $seconds s of service time, twice, the same commands"
    ;;
  restart)
    start_nodes first --checkpoint-every 0.2
    axis enable || fail "enable"
    # Learning starts at 20 s of service time (the run's): well past it, mid-segment.
    for _ in $(seq 600); do
      [ "$(find "$work/state-first" -name 'checkpoint-*.ehlc.json' -newer "$work/drive.toml" | wc -l)" -ge 1 ] &&
        grep -q '"version": [1-9]' "$work/state-first"/checkpoint-000001.ehlc.json 2>/dev/null && break
      sleep 0.1
    done
    sleep 1
    kill -KILL "$service"
    wait "$service" 2>/dev/null
    saved=$(json "$work/state-first/checkpoint-000001.ehlc.json" "d['total_version']")
    [ "$saved" -gt 0 ] || fail "the killed segment's checkpoint holds no learnt version"
    mv "$work/state-first" "$work/state-second"
    start_service second
    log="$work/serve-second.log"
    grep -q "^resume    from $work/state-second/checkpoint-000001.ehlc: version .* ($saved in all)" "$log" ||
      { fail "the service did not say it resumed from the checkpoint"; show "$log"; }
    wait_for "$work/plant-first.log" "the controller is gone\|within the peer timeout" ||
      { fail "the plant did not let the killed controller's run go"; show "$work/plant-first.log"; }
    axis enable || fail "enable after the restart"
    axis stop --at-tick 2000 || fail "stop after the restart"
    wait_for "$log" "^service   segment 1 ended" || { fail "the segment after the restart did not end"; show "$log"; }
    grep -q "^service   segment 1 starts from model version $saved " "$log" || { fail "the next segment did not start from the learnt model"; show "$log"; }
    [ -f "$work/state-second/checkpoint-000002.ehlc" ] || fail "the next segment's checkpoint is not numbered on"
    ;;
  *) unknown_case "$case" ;;
esac

finish "serve $case: all checks passed"
