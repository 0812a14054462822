#!/usr/bin/env bash
# End-to-end checks of the ehlc command line: the default run, the saved models, and clear
# errors for bad input. Usage: cli_test.sh EHLC_BINARY SOURCE_DIR
set -u
ehlc=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failures=0
check() {  # check DESCRIPTION COMMAND... : the command must succeed
  local what=$1; shift
  if ! "$@" >"$work/out" 2>&1; then echo "FAIL: $what"; cat "$work/out"; failures=$((failures + 1)); fi
}
expect_error() {  # expect_error DESCRIPTION PATTERN COMMAND... : must fail and print PATTERN
  local what=$1 pattern=$2; shift 2
  if "$@" >"$work/out" 2>&1; then echo "FAIL: $what (succeeded)"; failures=$((failures + 1)); return; fi
  grep -qF -- "$pattern" "$work/out" || { echo "FAIL: $what: expected '$pattern' in:"; cat "$work/out"; failures=$((failures + 1)); }
}

# The default run (the embedded incomplete-model experiment), in its quick version.
check "default run" "$ehlc" run --time-scale 0.1 --out "$work/default"
grep -q "error .* % RMS over the last" "$work/out" || { echo "FAIL: the default run printed no error"; cat "$work/out"; failures=$((failures + 1)); }
for f in metrics.json h.ehlc learning/figure.png learning/telemetry.csv learning/metrics.json learning/final-model.ehlc \
         no-learning/figure.png comparison.png; do
  [ -s "$work/default/$f" ] || { echo "FAIL: the default run did not write $f"; failures=$((failures + 1)); }
done
check "run of the default's scenario file" "$ehlc" run "$src/scenarios/fig23-25-incomplete-sine.toml" --time-scale 0.1 --no-plots --out "$work/file"
cmp -s "$work/default/learning/telemetry.csv" "$work/file/learning/telemetry.csv" || { echo "FAIL: the embedded default and its scenario file differ"; failures=$((failures + 1)); }

# Every experiment file runs in its quick version, and gives its golden command stream:
# tests/golden/check_golden.sh (golden.QuickCommandHashes).

check "engine demo" "$ehlc" run "$src/scenarios/engine-demo.toml" --out "$work/demo"
grep -q "held-out RMS error" "$work/out" || { echo "FAIL: the engine demo printed no test error"; failures=$((failures + 1)); }
for f in model.ehlc model.fll model-relearnt.ehlc metrics.json; do
  [ -s "$work/demo/$f" ] || { echo "FAIL: the engine demo did not write $f"; failures=$((failures + 1)); }
done
check "same run twice gives the same bytes" "$ehlc" run "$src/scenarios/engine-demo.toml" --out "$work/again"
cmp -s "$work/demo/model-relearnt.ehlc" "$work/again/model-relearnt.ehlc" || { echo "FAIL: two runs differ"; failures=$((failures + 1)); }
check "model info" "$ehlc" model info "$work/demo/model.ehlc"
grep -q "3375 cells" "$work/out" || { echo "FAIL: model info"; cat "$work/out"; failures=$((failures + 1)); }
check "export fll" "$ehlc" model export-fll "$work/demo/model.ehlc" -o "$work/m.fll"
# The same model but for the engine's name (the file's stem here, the scenario's in the run).
cmp -s <(tail -n +2 "$work/m.fll") <(tail -n +2 "$work/demo/model.fll") || { echo "FAIL: export-fll differs from the run's model.fll"; failures=$((failures + 1)); }

head -c 1000 "$work/demo/model.ehlc" >"$work/truncated.ehlc"
expect_error "truncated model" "truncated" "$ehlc" model info "$work/truncated.ehlc"
cp "$work/demo/model.ehlc" "$work/corrupt.ehlc"
printf '\x55' | dd of="$work/corrupt.ehlc" bs=1 seek=5000 conv=notrunc status=none
expect_error "corrupted model" "checksum mismatch" "$ehlc" model info "$work/corrupt.ehlc"
expect_error "not a model" "not an ehlc rule base" "$ehlc" model info "$src/scenarios/engine-demo.toml"
sed 's/^sets = .*/sets = [15, 300, 15]/' "$src/scenarios/engine-demo.toml" >"$work/bad.toml"
expect_error "bad scenario" "model.sets[1] = 300 is outside [2, 255]" "$ehlc" run "$work/bad.toml" --out "$work/bad"
[ -e "$work/bad" ] && { echo "FAIL: a rejected scenario wrote output"; failures=$((failures + 1)); }
expect_error "time scale on the engine demo" "apply to experiments, not to the engine demo" "$ehlc" run "$src/scenarios/engine-demo.toml" --time-scale 0.5 --out "$work/demo-ts"
expect_error "missing scenario" "does not exist" "$ehlc" run "$work/nope.toml"
sed 's/^learning = "off"/lerning = "off"/' "$src/scenarios/fig23-25-incomplete-sine.toml" >"$work/bad-variant.toml"
expect_error "bad variant key" "unknown key 'lerning' in [variant[1]]" "$ehlc" run "$work/bad-variant.toml" --out "$work/bad-variant"
[ -e "$work/bad-variant" ] && { echo "FAIL: a rejected experiment wrote output"; failures=$((failures + 1)); }
expect_error "bad time scale" "--time-scale" "$ehlc" run --time-scale 2
expect_error "unknown command" "subcommand" "$ehlc" fly

check "plant characterisation with figures" "$ehlc" plant -o "$work/plant"
for f in characteristic.png drift.png p_sine.png dead_zones.csv drift.csv p_sine.csv summary.json; do
  [ -s "$work/plant/$f" ] || { echo "FAIL: plant did not write $f"; failures=$((failures + 1)); }
done
grep -q "load   0 kg: at rest for omega in" "$work/out" || { echo "FAIL: plant summary"; cat "$work/out"; failures=$((failures + 1)); }
sed 's/^rod_m = .*/rod_m = 0.045/' "$src/scenarios/plant/lab-rig.toml" >"$work/bad-rig.toml"
expect_error "inconsistent plant" "rod_m must be > 0 and smaller than bore_m" "$ehlc" plant --params "$work/bad-rig.toml" -o "$work/bad-plant"

check "control, lockstep" "$ehlc" control --seconds 4
grep -q "snapshots   19 published, 19 applied, 0 rejected" "$work/out" || { echo "FAIL: control lockstep"; cat "$work/out"; failures=$((failures + 1)); }
hash_lockstep=$(grep "commands" "$work/out")
check "control, single thread" "$ehlc" control --seconds 4 --mode single-thread --csv "$work/control.csv"
[ "$(grep "commands" "$work/out")" = "$hash_lockstep" ] || { echo "FAIL: single-thread and lockstep commands differ"; failures=$((failures + 1)); }
# A row per tick: the run's 4000, then its safe stop's (the report says how many), each with its state.
tail_ticks=$(sed -n 's/^stop        .*; \([0-9]*\) ticks after the run$/\1/p' "$work/out")
[ "$(wc -l <"$work/control.csv")" -eq $((4001 + ${tail_ticks:-0})) ] && [ "${tail_ticks:-0}" -gt 0 ] ||
  { echo "FAIL: telemetry CSV should have 4000 rows and the stop's ${tail_ticks:-?}"; failures=$((failures + 1)); }
tail -1 "$work/control.csv" | grep -q ",disabled,2,[^,]*$" || { echo "FAIL: the CSV's last row is not the valve, disabled"; failures=$((failures + 1)); }
check "control, anticipating" "$ehlc" control --seconds 4 --anticipation reference-velocity --anticipation-lead 0.03
grep -q "compensator h\*(y_ref, v_ref, y)" "$work/out" && [ "$(grep "commands" "$work/out")" != "$hash_lockstep" ] ||
  { echo "FAIL: control --anticipation asks h* as without it"; cat "$work/out"; failures=$((failures + 1)); }
grep -q "compensator h\*(y_ref, v_ref, y), feedback-error learning" "$work/out" ||
  { echo "FAIL: control --anticipation does not learn by feedback error by default"; cat "$work/out"; failures=$((failures + 1)); }
check "control, anticipating, the recency mean" "$ehlc" control --seconds 4 --anticipation reference-velocity --learning recency-mean
grep -q "compensator h\*(y_ref, v_ref, y), recency-mean learning" "$work/out" ||
  { echo "FAIL: control --learning recency-mean"; cat "$work/out"; failures=$((failures + 1)); }
grep -q "compensator h\*(y_ref, v, y), recency-mean learning" <("$ehlc" control --seconds 1) ||
  { echo "FAIL: control without anticipation should learn by the recency mean"; failures=$((failures + 1)); }
expect_error "control, a lead without anticipation" "--anticipation-lead needs --anticipation reference-velocity" \
  "$ehlc" control --anticipation-lead 0.03
check "control, real time with the real-time setup" "$ehlc" control --seconds 1 --mode realtime --rt
grep -q "^wake-up" "$work/out" && grep -q "^rt " "$work/out" || { echo "FAIL: control realtime report"; cat "$work/out"; failures=$((failures + 1)); }
expect_error "control with a bad mode" "--mode: 'fastest' is not one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'" \
  "$ehlc" control --mode fastest
sed 's/^controller = "indirect"/controller = "indirect"\nruntime = "fastest"/' "$src/scenarios/fig23-25-incomplete-sine.toml" >"$work/bad-runtime.toml"
expect_error "bad runtime" "control.runtime = 'fastest' is not one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'" \
  "$ehlc" run "$work/bad-runtime.toml" --out "$work/bad-runtime"
[ -e "$work/bad-runtime" ] && { echo "FAIL: a scenario with a bad runtime wrote output"; failures=$((failures + 1)); }
check "run help" "$ehlc" run --help
grep -qF "default: the embedded scenario fig23-25-incomplete-sine" "$work/out" || { echo "FAIL: run --help does not name the default"; cat "$work/out"; failures=$((failures + 1)); }

if [ "$failures" -eq 0 ]; then echo "cli: all checks passed"; fi
exit "$failures"
