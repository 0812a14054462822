#!/usr/bin/env bash
# The command streams of every shipped scenario against tests/golden/command_hashes.txt.
#
#   check_golden.sh EHLC SOURCE_DIR quick [NAME|!NAME]   every scenario at --time-scale 0.05
#                                           (every preset); with NAME that scenario alone, with
#                                           !NAME all the others, so that ctest runs the two
#                                           halves side by side
#   check_golden.sh EHLC SOURCE_DIR full    `ehlc results` at full length (release): it must
#                                           exit 0 (every target of the table holds, among them
#                                           no unstable run on the two-thread runtime), give the
#                                           hashes, and docs/results.md must be what it measures
#
# Any difference fails and names the run: a build that changes one bit of one command (another
# optimisation level, a sanitizer, a refactoring) is caught.
# shellcheck source-path=SCRIPTDIR source=../lib.sh
. "$(dirname "$0")/../lib.sh"  # $work, fail, finish (tests/lib.sh)
ehlc=$1
src=$2
mode=$3
only=${4:-}
golden="$src/tests/golden/command_hashes.txt"
scale=$([ "$mode" = full ] && echo 1 || echo 0.05)

if [ "$mode" = full ]; then
  # From a scratch directory with the scenarios beside it, so the table names the same paths
  # as docs/results.md.
  ln -s "$src/scenarios" "$work/scenarios"
  # One scenario at a time: ctest -j2 runs a test beside this one, and the scenarios side by side
  # (the default) would take both cores from it; the quick stability half runs its cases so.
  (cd "$work" && "$ehlc" results --no-plots --jobs 1 --table results.md >"$work/log" 2>&1) || {
    cat "$work/log"; echo "FAIL: ehlc results failed"; exit 1; }
  runs="$work/out/results"
else
  for f in "$src"/scenarios/*.toml "$src"/scenarios/eval/*.toml; do
    name=$(basename "$f" .toml)
    case $f in */eval/*) name=eval-$name ;; esac  # the scenario's own name, as `ehlc results` names it
    [ "$name" = engine-demo ] && continue
    case $only in
      "") ;;
      !*) [ "$name" != "${only#!}" ] || continue ;;
      *) [ "$name" = "$only" ] || continue ;;
    esac
    "$ehlc" run "$f" --time-scale 0.05 --no-plots --out "$work/runs/$name" >"$work/log" 2>&1 || {
      cat "$work/log"; echo "FAIL: $name did not run"; exit 1; }
  done
  runs="$work/runs"
fi

/usr/bin/python3 - "$golden" "$scale" "$runs" "$only" <<'PY' || failures=$((failures + 1))  # it prints its own FAIL lines
import glob, json, os, sys
golden, scale, runs, only = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]


def ours(run):
    """Whether the file's run is this check's: NAME's alone, all but NAME's (!NAME), or every one."""
    scenario = run.split("/")[0]
    if not only:
        return True
    return scenario != only[1:] if only.startswith("!") else scenario == only


expected = {}
for line in open(golden):
    parts = line.split()
    if len(parts) == 3 and not line.startswith("#") and parts[0] == scale:
        if ours(parts[1]):
            expected[parts[1]] = parts[2]
measured = {}
for f in glob.glob(os.path.join(runs, "*", "*", "metrics.json")):
    run = os.path.relpath(os.path.dirname(f), runs)
    measured[run] = json.load(open(f))["command_hash"]
bad = 0
for run in sorted(set(expected) | set(measured)):
    e, m = expected.get(run), measured.get(run)
    if e != m:
        bad += 1
        print(f"FAIL: {run} at time scale {scale}: golden {e or '(none)'}, measured {m or '(no run)'}")
print(f"golden: {len(measured)} runs at time scale {scale}{' (' + only + ')' if only else ''}, "
      f"{bad} different from tests/golden/command_hashes.txt")
# One scenario alone may hold none of the runs the file keeps (the stability scenario's cases lie
# deeper: its half shows they run, under the sanitizers too, and the full run's results table
# checks what they measure); every scenario, or all but one, must.
sys.exit(1 if bad or (not measured and (not only or only.startswith("!"))) else 0)
PY
if [ "$mode" = full ]; then
  if diff -u "$src/docs/results.md" "$work/results.md" >"$work/diff"; then
    echo "golden: docs/results.md is what this build measures"
  else
    head -40 "$work/diff"
    fail "docs/results.md differs from what this build measures (./setup.sh results rewrites it)"
  fi
fi
# shellcheck disable=SC2119  # no message: the summary above is the python's
finish
