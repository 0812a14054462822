#!/usr/bin/env bash
# Runs a benchmark program briefly and checks that its output ends with figure lines
# (`figure <name> <value> <unit>`), one per headline figure. Format only: timings are not
# judged here. Usage: check_figures.sh BENCH_BINARY EXPECTED_FIGURE_COUNT [ARGS...]
# (ARGS default to a minimal Google Benchmark run.)
set -u
bin=$1
count=$2
shift 2
[ $# -gt 0 ] || set -- --benchmark_min_time=0.001
out=$("$bin" "$@" 2>&1) || { echo "$out"; echo "FAIL: $bin exited non-zero"; exit 1; }
tail=$(printf '%s\n' "$out" | tail -n "$count")
bad=$(printf '%s\n' "$tail" | grep -cvE '^figure [a-z0-9_]+ [-+0-9.eE]+ [A-Za-z/%]+$')
if [ "$bad" -ne 0 ]; then
  printf '%s\n' "$tail"
  echo "FAIL: the last $count lines are not all figure lines"
  exit 1
fi
printf '%s\n' "$tail"
