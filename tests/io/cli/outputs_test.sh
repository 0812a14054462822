#!/usr/bin/env bash
# Nothing lost (issue 14): every output directory written whole or not at all, and every lost
# write an error. Usage: outputs_test.sh CASE EHLC_BINARY, one ctest test per case:
#
#   killed-run   a run SIGKILLed mid-way leaves the previous complete result, byte for byte, and
#                the next run clears the dead run's DIR.tmp-PID
#   full-disk    writes failing with EFBIG (RLIMIT_FSIZE, SIGXFSZ ignored): exit 1, the file
#                named, the previous result intact, no temporary left behind
#   stdout       a write error on standard output or standard error (/dev/full): exit 1 and a
#                message (on standard error when standard output failed)
#   not-output   a directory without the .ehlc-output marker is never replaced
#   no-plots     --no-plots runs do not list figure.png among their outputs
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
case=$1
ehlc=$2
show() { sed 's/^/    /' "$1"; }  # indented, whole
# A digest of every file under DIR with its name: equal digests, the same output.
digest() { (cd "$1" && find . -type f -print0 | sort -z | xargs -0 sha256sum) | sha256sum | cut -d' ' -f1; }
quick() { "$ehlc" run --time-scale 0.05 --no-plots "$@"; }

case "$case" in
  killed-run)
    quick --out "$work/out" >"$work/first.log" 2>&1 || { fail "the first run"; show "$work/first.log"; }
    before=$(digest "$work/out")
    # A longer run (time scale 0.3, about 3 s here) killed once its staging directory holds a
    # run's telemetry: mid-way, with files written.
    "$ehlc" run --time-scale 0.3 --no-plots --out "$work/out" >"$work/killed.log" 2>&1 &
    pid=$!
    for _ in $(seq 200); do
      ls "$work"/out.tmp-$pid/*/telemetry.csv >/dev/null 2>&1 && break
      sleep 0.02
    done
    [ -d "$work/out.tmp-$pid" ] || fail "no staging directory out.tmp-$pid while the run ran"
    ls "$work"/out.tmp-$pid/*/telemetry.csv >/dev/null 2>&1 || fail "the run wrote no telemetry.csv before it was killed"
    kill -KILL $pid
    wait $pid 2>/dev/null
    [ "$(digest "$work/out")" = "$before" ] || fail "the killed run changed the previous complete result"
    quick --out "$work/out" >"$work/after.log" 2>&1 || { fail "the run after the killed one"; show "$work/after.log"; }
    [ "$(digest "$work/out")" = "$before" ] || fail "the run after the killed one differs from the first"
    [ -e "$work/out.tmp-$pid" ] && fail "the next run left the killed run's out.tmp-$pid"
    ;;

  full-disk)
    quick --out "$work/out" >"$work/first.log" 2>&1 || { fail "the first run"; show "$work/first.log"; }
    before=$(digest "$work/out")
    # 40 KiB per file (ulimit -f counts KiB): each run's telemetry.csv (about 100 KB) is too large.
    (ulimit -f 40; trap '' XFSZ; exec "$ehlc" run --time-scale 0.05 --no-plots --out "$work/out") >"$work/full.log" 2>&1
    code=$?
    [ $code -eq 1 ] || { fail "a run out of file size exited $code, not 1"; show "$work/full.log"; }
    grep -q "^ehlc: error: cannot write .*telemetry.csv: .*File too large" "$work/full.log" ||
      { fail "no error naming the file and the reason"; show "$work/full.log"; }
    [ "$(digest "$work/out")" = "$before" ] || fail "the failed run changed the previous complete result"
    left=$(find "$work" -name '*.tmp-*')
    [ -z "$left" ] || fail "temporaries left behind: $left"
    # A single file (export-fll -o) and a new directory: the same, nothing under the final name.
    (ulimit -f 8; trap '' XFSZ; exec "$ehlc" model export-fll "$work/out/h.ehlc" -o "$work/h.fll") >"$work/fll.log" 2>&1 &&
      fail "export-fll out of file size succeeded"
    grep -q "cannot write $work/h.fll: .*File too large" "$work/fll.log" || { fail "export-fll's error"; show "$work/fll.log"; }
    [ -e "$work/h.fll" ] && fail "export-fll left a partial h.fll"
    (ulimit -f 40; trap '' XFSZ; exec "$ehlc" run --time-scale 0.05 --no-plots --out "$work/new") >"$work/new.log" 2>&1 &&
      fail "a run into a new directory out of file size succeeded"
    [ -e "$work/new" ] && fail "a failed run into a new directory left it"
    ;;

  stdout)
    quick --out "$work/out" >"$work/first.log" 2>&1 || { fail "the first run"; show "$work/first.log"; }
    "$ehlc" model export-fll "$work/out/h.ehlc" >/dev/full 2>"$work/err"
    code=$?
    [ $code -eq 1 ] || fail "export-fll > /dev/full exited $code, not 1"
    grep -q "^ehlc: error: cannot write standard output" "$work/err" || { fail "export-fll > /dev/full: no message"; show "$work/err"; }
    quick --out "$work/out" >/dev/full 2>"$work/err"
    code=$?
    [ $code -eq 1 ] || fail "ehlc run > /dev/full exited $code, not 1"
    grep -q "^ehlc: error: cannot write standard output" "$work/err" || { fail "ehlc run > /dev/full: no message"; show "$work/err"; }
    # Standard error: export-fll -o reports "wrote FILE" there.
    "$ehlc" model export-fll "$work/out/h.ehlc" -o "$work/h.fll" 2>/dev/full
    code=$?
    [ $code -eq 1 ] || fail "export-fll -o F 2> /dev/full exited $code, not 1"
    [ -s "$work/h.fll" ] || fail "export-fll -o F 2> /dev/full wrote no h.fll"
    "$ehlc" model info "$work/out/h.ehlc" >"$work/info" 2>/dev/full || fail "model info with a healthy stdout failed"
    ;;

  not-output)
    mkdir -p "$work/data" && echo precious >"$work/data/notes.txt"
    quick --out "$work/data" >"$work/log" 2>&1 && fail "a run replaced a directory that is not an ehlc output"
    grep -qF "ehlc: error: refusing to replace $work/data: it is not an ehlc output directory (no .ehlc-output in it)" "$work/log" ||
      { fail "the refusal does not name the directory"; show "$work/log"; }
    [ "$(cat "$work/data/notes.txt")" = precious ] && [ "$(ls -A "$work/data")" = notes.txt ] ||
      fail "the refused directory changed"
    "$ehlc" plant --no-plots -o "$work/data" >"$work/log" 2>&1 && fail "ehlc plant replaced a directory that is not an ehlc output"
    echo x >"$work/file"
    quick --out "$work/file" >"$work/log" 2>&1 && fail "a run replaced a file"
    grep -qF "exists and is not a directory" "$work/log" || { fail "the refusal of a file"; show "$work/log"; }
    # An empty directory (mktemp -d) is taken; the output then carries the marker.
    mkdir "$work/empty"
    quick --out "$work/empty" >"$work/log" 2>&1 || { fail "a run into an empty directory"; show "$work/log"; }
    [ -f "$work/empty/.ehlc-output" ] || fail "the output has no .ehlc-output marker"
    [ -z "$(find "$work" -name '*.tmp-*')" ] || fail "temporaries left behind"
    ;;

  no-plots)
    quick --out "$work/out" >"$work/log" 2>&1 || { fail "the run"; show "$work/log"; }
    grep -q "^output  " "$work/log" || { fail "no output summary"; show "$work/log"; }
    grep -q "figure.png" "$work/log" && { fail "--no-plots lists figure.png"; show "$work/log"; }
    find "$work/out" -name '*.png' | grep -q . && fail "--no-plots drew a figure"
    grep -q "telemetry.csv, metrics.json" "$work/log" || { fail "the summary lists no telemetry.csv, metrics.json"; show "$work/log"; }
    ;;

  *) unknown_case "$case" ;;
esac
finish "outputs $case: ok"
