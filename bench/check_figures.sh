#!/usr/bin/env bash
# Runs a benchmark program briefly and checks that its output ends with figure lines
# (`figure <name> <value> <unit>`), one per headline figure. Format only: timings are not
# judged here. Usage: check_figures.sh BENCH_BINARY EXPECTED_FIGURE_COUNT
set -u
out=$("$1" --benchmark_min_time=0.001 2>&1) || { echo "$out"; echo "FAIL: $1 exited non-zero"; exit 1; }
tail=$(printf '%s\n' "$out" | tail -n "$2")
bad=$(printf '%s\n' "$tail" | grep -cvE '^figure [a-z0-9_]+ [-+0-9.eE]+ [A-Za-z/%]+$')
if [ "$bad" -ne 0 ]; then
  printf '%s\n' "$tail"
  echo "FAIL: the last $2 lines are not all figure lines"
  exit 1
fi
printf '%s\n' "$tail"
