#!/usr/bin/env bash
# `ehlc echo` end to end on an empty domain of its own: a second of a topic as JSON lines
# (nothing to print, exit 0), the end on SIGINT and SIGTERM (exit 0), and an unknown topic
# (exit 1, the error names it and the known topics). Usage: echo_test.sh EHLC_BINARY DOMAIN
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, finish (tests/lib.sh)
ehlc=$1
domain=$2
# fail MESSAGE: the lib's, and what the last command printed
fail() { echo "FAIL: $1"; cat "$work/out" "$work/err" 2>/dev/null; failures=$((failures + 1)); }

start=$(date +%s)
"$ehlc" echo ehlc_event --domain "$domain" --max-seconds 1 --json >"$work/out" 2>"$work/err"
rc=$?
[ "$rc" -eq 0 ] || fail "echo --max-seconds 1 --json exited $rc"
[ -s "$work/out" ] && fail "echo of an empty domain printed samples"
[ $(($(date +%s) - start)) -le 15 ] || fail "echo --max-seconds 1 took more than 15 s"

for signal in INT TERM; do
  "$ehlc" echo ehlc_actuator_state --domain "$domain" >"$work/out" 2>"$work/err" &
  pid=$!
  sleep 1.5  # past the start, where the handlers are installed
  kill -s "$signal" "$pid"
  wait "$pid"
  rc=$?
  [ "$rc" -eq 0 ] || fail "echo ended by SIG$signal exited $rc"
done

if "$ehlc" echo ehlc_nope --domain "$domain" --max-seconds 1 >"$work/out" 2>"$work/err"; then
  fail "echo of an unknown topic succeeded"
else
  for want in "no topic 'ehlc_nope'" "'ehlc_actuator_state'" "'ehlc_event'"; do
    grep -qF -- "$want" "$work/err" || fail "the error for an unknown topic does not name $want"
  done
fi

finish "cli echo: all checks passed"
