#!/usr/bin/env bash
# The limits at the edge of the command line, one case per ctest test: each a bad input that,
# unchecked, would crash, hang or be silently accepted, refused with a message naming the file,
# key or flag, the value and what is allowed, before anything runs:
#   deep-keys      a dotted key and a table header of 50,000 parts (unchecked: the parser's
#                  recursion overflows the stack) in a scenario (run, results) and a plant file
#                  (plant, control): exit 1
#   nan-flags      --seconds nan (a run without end), --learn-from nan (learning silently off),
#                  inf and nan for the other numeric flags: refused naming the flag
#   not-regular    /dev/zero (memory without bound) and a FIFO (a hang) as a scenario, a plant
#                  file and a model; a 2 MiB scenario: refused naming the file and the cap
#   long-title     a title over 4096 bytes (unchecked, copied into every metrics.json)
#   stroke         a plant of 10 mm stroke against the 50 mm reference: run and control refuse it
#   memory         seconds = 1e6 at a 10 us period (more memory than the machine has, found only
#                  hours in): refused with the figure it would need; --memory-budget-mb
#   table-path     results --table under a file: refused before the first run
# Usage: edge_test.sh CASE EHLC_BINARY SOURCE_DIR
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, finish (tests/lib.sh)
case=$1
ehlc=$2
src=$3
# refused DESCRIPTION CODE PATTERN COMMAND...: exits CODE within 20 s and prints PATTERN.
refused() {
  local what=$1 code=$2 pattern=$3; shift 3
  timeout -k 5 20 "$@" >"$work/out" 2>&1
  local got=$?
  if [ "$got" -ne "$code" ]; then fail "$what: exit $got, expected $code"; cat "$work/out"; return; fi
  grep -qF -- "$pattern" "$work/out" || { fail "$what: expected '$pattern' in:"; cat "$work/out"; }
}
parts() { python3 -c "import sys; print('.'.join(['a'] * int(sys.argv[1])))" "$1"; }
scenario=$src/scenarios/fig06-16-p-only.toml
rig=$src/scenarios/plant/lab-rig.toml

case $case in
  deep-keys)
    { cat "$scenario"; echo "$(parts 50000) = 1"; } >"$work/deep-key.toml"
    { cat "$scenario"; echo "[$(parts 50000)]"; } >"$work/deep-header.toml"
    line=$(($(wc -l <"$scenario") + 1))
    refused "run, dotted key" 1 "deep-key.toml:$line: a key of 50000 parts; at most 16 are allowed" \
      "$ehlc" run "$work/deep-key.toml" --out "$work/o1"
    refused "run, table header" 1 "deep-header.toml:$line: a table header of 50000 parts; at most 16 are allowed" \
      "$ehlc" run "$work/deep-header.toml" --out "$work/o2"
    mkdir "$work/scenarios" && cp "$work/deep-key.toml" "$work/scenarios/"
    refused "results" 1 "a key of 50000 parts; at most 16 are allowed" \
      "$ehlc" results --scenarios "$work/scenarios" --out "$work/o3" --table "$work/results.md"
    { cat "$rig"; echo "[$(parts 50000)]"; } >"$work/deep-rig.toml"
    rig_line=$(($(wc -l <"$rig") + 1))
    refused "plant" 1 "deep-rig.toml:$rig_line: a table header of 50000 parts" "$ehlc" plant --params "$work/deep-rig.toml" -o "$work/o4"
    refused "control" 1 "deep-rig.toml:$rig_line: a table header of 50000 parts" "$ehlc" control --params "$work/deep-rig.toml"
    python3 -c "print('x = ' + '[' * 50000 + ']' * 50000)" >"$work/deep-array.toml"
    refused "run, nested arrays" 1 "deep-array.toml:1: arrays and inline tables nested 50000 deep; at most 16 are allowed" \
      "$ehlc" run "$work/deep-array.toml"
    for o in o1 o2 o3 o4; do [ -e "$work/$o" ] && fail "a refused input wrote $o"; done
    ;;
  nan-flags)
    # CLI11 refuses a command line with its own exit codes (105 for a validation).
    refused "control --seconds nan" 105 "--seconds: 'nan' is not a finite number in [0.001, 1e+06]" \
      "$ehlc" control --seconds nan
    refused "control --learn-from nan" 105 "--learn-from: 'nan' is not a finite number in [0, 1e+06]" \
      "$ehlc" control --learn-from nan
    refused "control --period-us inf" 105 "--period-us: 'inf' is not a finite number in [10, 1e+06]" \
      "$ehlc" control --period-us inf
    refused "run --time-scale nan" 105 "--time-scale: 'nan' is not a finite number in [0.001, 1]" "$ehlc" run --time-scale nan
    refused "results --time-scale -nan" 105 "--time-scale: '-nan' is not a finite number" "$ehlc" results --time-scale -nan
    refused "plant-node --initial-position-m nan" 105 "--initial-position-m: 'nan' is not a finite number" \
      "$ehlc" plant-node --initial-position-m nan
    refused "axis --timeout inf" 105 "--timeout: 'inf' is not a finite number in [0.1, 3600]" "$ehlc" axis stop --timeout inf
    refused "echo --max-seconds nan" 105 "--max-seconds: 'nan' is not a finite number" "$ehlc" echo x --max-seconds nan
    refused "control --checkpoint-every nan" 105 "--checkpoint-every: 'nan' is not a finite number in [0.01, 86400]" \
      "$ehlc" control --checkpoint c.ehlc --checkpoint-every nan
    refused "run --checkpoint-every inf" 105 "--checkpoint-every: 'inf' is not a finite number" "$ehlc" run --checkpoint-every inf
    refused "bench latency --block-seconds 10,nan" 105 "--block-seconds: 'nan' is not a finite number in [1, 86400]" \
      "$ehlc" bench latency --block-seconds 10,nan
    # A finite value still runs as before.
    timeout 60 "$ehlc" control --seconds 0.5 --learn-from 0.1 >"$work/out" 2>&1 || { fail "control with finite flags"; cat "$work/out"; }
    ;;
  not-regular)
    mkfifo "$work/fifo.toml"
    refused "run /dev/zero" 1 "scenario /dev/zero is not a regular file (a character device): only regular files are read" \
      "$ehlc" run /dev/zero
    refused "run FIFO" 1 "scenario $work/fifo.toml is not a regular file (a FIFO): only regular files are read" \
      "$ehlc" run "$work/fifo.toml"
    refused "plant --params FIFO" 1 "plant file $work/fifo.toml is not a regular file (a FIFO)" \
      "$ehlc" plant --params "$work/fifo.toml" -o "$work/p"
    refused "control --model /dev/zero" 1 "--model /dev/zero /dev/zero is not a regular file (a character device)" \
      "$ehlc" control --model /dev/zero
    refused "model info FIFO" 1 "rule base $work/fifo.toml is not a regular file (a FIFO)" "$ehlc" model info "$work/fifo.toml"
    { cat "$scenario"; head -c 2097152 /dev/zero | tr '\0' '#'; } >"$work/big.toml"
    refused "run, 2 MiB scenario" 1 "scenario $work/big.toml holds $(stat -c %s "$work/big.toml") bytes, more than the 1048576 allowed" \
      "$ehlc" run "$work/big.toml" --out "$work/big"
    [ -e "$work/big" ] && fail "a refused scenario wrote output"
    ;;
  long-title)
    title=$(head -c 5000 /dev/zero | tr '\0' 't')
    sed "s/^title = .*/title = \"$title\"/" "$scenario" >"$work/title.toml"
    refused "run, 5000-byte title" 1 "title.toml: scenario.title is 5000 bytes long; at most 4096 are allowed" \
      "$ehlc" run "$work/title.toml" --out "$work/t"
    [ -e "$work/t" ] && fail "a refused scenario wrote output"
    ;;
  stroke)
    sed 's/^stroke_m = .*/stroke_m = 0.01/' "$rig" >"$work/short-rig.toml"
    refused "control --params, 10 mm stroke" 1 \
      "ehlc control: the reference 0.125 +- 0.05 m (from 0.075 to 0.175 m) leaves the plant's stroke [0, 0.01] m" \
      "$ehlc" control --params "$work/short-rig.toml"
    sed "s|^\[plant\]|[plant]\nparams = \"$work/short-rig.toml\"|" "$scenario" >"$work/short.toml"
    grep -q "^params = " "$work/short.toml" || { echo "[plant]"; echo "params = \"$work/short-rig.toml\""; } >>"$work/short.toml"
    refused "run, 10 mm stroke" 1 "leaves the plant's stroke [0, 0.01] m" "$ehlc" run "$work/short.toml" --out "$work/s"
    [ -e "$work/s" ] && fail "a refused scenario wrote output"
    ;;
  memory)
    sed 's/^seconds = .*/seconds = 1e6/; s/^\[control\]/[control]\nperiod_us = 10.0/' "$scenario" >"$work/long.toml"
    refused "run, 1e6 s at 10 us" 1 "the run would need about" "$ehlc" run "$work/long.toml" --out "$work/l"
    grep -q "GiB of memory (1e+11 ticks of records" "$work/out" || { fail "the refusal gives no figure"; cat "$work/out"; }
    refused "run, a budget of 1 MiB" 1 "more than the memory budget of 1.0 MiB (--memory-budget-mb)" \
      "$ehlc" run "$scenario" --memory-budget-mb 1 --out "$work/m"
    [ -e "$work/l" ] || [ -e "$work/m" ] && fail "a refused scenario wrote output"
    ;;
  table-path)
    mkdir "$work/scenarios" && cp "$scenario" "$work/scenarios/" && touch "$work/file"
    refused "results --table under a file" 1 "--table $work/file/results.md cannot be written: $work/file is not a directory" \
      "$ehlc" results --scenarios "$work/scenarios" --out "$work/runs" --time-scale 0.05 --table "$work/file/results.md"
    [ -e "$work/runs" ] && fail "results ran before refusing its table"
    refused "results --table a directory" 1 "--table $work/scenarios is a directory; it must name a file" \
      "$ehlc" results --scenarios "$work/scenarios" --out "$work/runs" --time-scale 0.05 --table "$work/scenarios"
    ;;
  *) unknown_case "$case" ;;
esac
finish "edge $case: all checks passed"
