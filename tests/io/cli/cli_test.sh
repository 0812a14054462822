#!/usr/bin/env bash
# End-to-end checks of the ehlc command line: the default run, the saved models, and clear
# errors for bad input. Usage: cli_test.sh EHLC_BINARY SOURCE_DIR
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, check COMMAND, expect_error PATTERN COMMAND, finish
ehlc=$1
src=$2

# The default run (the embedded incomplete-model experiment), in its quick version.
check "default run" "$ehlc" run --time-scale 0.1 --out "$work/default"
grep -q "error .* % RMS over the last" "$work/out" || { fail "the default run printed no error"; cat "$work/out"; }
for f in metrics.json h.ehlc learning/figure.png learning/telemetry.csv learning/metrics.json learning/final-model.ehlc \
         no-learning/figure.png comparison.png; do
  [ -s "$work/default/$f" ] || fail "the default run did not write $f"
done
check "run of the default's scenario file" "$ehlc" run "$src/scenarios/fig23-25-incomplete-sine.toml" --time-scale 0.1 --no-plots --out "$work/file"
cmp -s "$work/default/learning/telemetry.csv" "$work/file/learning/telemetry.csv" || fail "the embedded default and its scenario file differ"

# Every experiment file runs in its quick version, and gives its golden command stream:
# tests/golden/check_golden.sh (golden.QuickCommandHashes).

check "engine demo" "$ehlc" run "$src/scenarios/engine-demo.toml" --out "$work/demo"
grep -q "held-out RMS error" "$work/out" || fail "the engine demo printed no test error"
for f in model.ehlc model.fll model-relearnt.ehlc metrics.json; do
  [ -s "$work/demo/$f" ] || fail "the engine demo did not write $f"
done
check "same run twice gives the same bytes" "$ehlc" run "$src/scenarios/engine-demo.toml" --out "$work/again"
cmp -s "$work/demo/model-relearnt.ehlc" "$work/again/model-relearnt.ehlc" || fail "two runs differ"
check "model info" "$ehlc" model info "$work/demo/model.ehlc"
grep -q "3375 cells" "$work/out" || { fail "model info"; cat "$work/out"; }
check "export fll" "$ehlc" model export-fll "$work/demo/model.ehlc" -o "$work/m.fll"
# The same model but for the engine's name (the file's stem here, the scenario's in the run).
cmp -s <(tail -n +2 "$work/m.fll") <(tail -n +2 "$work/demo/model.fll") || fail "export-fll differs from the run's model.fll"

head -c 1000 "$work/demo/model.ehlc" >"$work/truncated.ehlc"
expect_error "truncated model" "truncated" "$ehlc" model info "$work/truncated.ehlc"
cp "$work/demo/model.ehlc" "$work/corrupt.ehlc"
printf '\x55' | dd of="$work/corrupt.ehlc" bs=1 seek=5000 conv=notrunc status=none
expect_error "corrupted model" "checksum mismatch" "$ehlc" model info "$work/corrupt.ehlc"
expect_error "not a model" "not an ehlc rule base" "$ehlc" model info "$src/scenarios/engine-demo.toml"
sed 's/^sets = .*/sets = [15, 300, 15]/' "$src/scenarios/engine-demo.toml" >"$work/bad.toml"
expect_error "bad scenario" "model.sets[1] = 300 is outside [2, 255]" "$ehlc" run "$work/bad.toml" --out "$work/bad"
[ -e "$work/bad" ] && fail "a rejected scenario wrote output"
expect_error "time scale on the engine demo" "apply to experiments, not to the engine demo" "$ehlc" run "$src/scenarios/engine-demo.toml" --time-scale 0.5 --out "$work/demo-ts"
expect_error "missing scenario" "does not exist" "$ehlc" run "$work/nope.toml"
sed 's/^learning = "off"/lerning = "off"/' "$src/scenarios/fig23-25-incomplete-sine.toml" >"$work/bad-variant.toml"
expect_error "bad variant key" "unknown key 'lerning' in [variant[1]]" "$ehlc" run "$work/bad-variant.toml" --out "$work/bad-variant"
[ -e "$work/bad-variant" ] && fail "a rejected experiment wrote output"
expect_error "bad time scale" "--time-scale" "$ehlc" run --time-scale 2
expect_error "unknown command" "subcommand" "$ehlc" fly

check "plant characterisation with figures" "$ehlc" plant -o "$work/plant"
for f in characteristic.png drift.png p_sine.png dead_zones.csv drift.csv p_sine.csv summary.json; do
  [ -s "$work/plant/$f" ] || fail "plant did not write $f"
done
grep -q "load   0 kg: at rest for omega in" "$work/out" || { fail "plant summary"; cat "$work/out"; }
sed 's/^rod_m = .*/rod_m = 0.045/' "$src/scenarios/plant/lab-rig.toml" >"$work/bad-rig.toml"
expect_error "inconsistent plant" "rod_m must be > 0 and smaller than bore_m" "$ehlc" plant --params "$work/bad-rig.toml" -o "$work/bad-plant"

check "control, lockstep" "$ehlc" control --seconds 4
grep -q "snapshots   19 published, 19 applied, 0 rejected" "$work/out" || { fail "control lockstep"; cat "$work/out"; }
hash_lockstep=$(grep "commands" "$work/out")
check "control, single thread" "$ehlc" control --seconds 4 --mode single-thread --csv "$work/control.csv"
[ "$(grep "commands" "$work/out")" = "$hash_lockstep" ] || fail "single-thread and lockstep commands differ"
# A row per tick: the run's 4000, then its safe stop's (the report says how many), each with its state.
tail_ticks=$(sed -n 's/^stop        .*; \([0-9]*\) ticks after the run$/\1/p' "$work/out")
[ "$(wc -l <"$work/control.csv")" -eq $((4001 + ${tail_ticks:-0})) ] && [ "${tail_ticks:-0}" -gt 0 ] ||
  fail "telemetry CSV should have 4000 rows and the stop's ${tail_ticks:-?}"
tail -1 "$work/control.csv" | grep -q ",disabled,2,[^,]*$" || fail "the CSV's last row is not the valve, disabled"
check "control, anticipating" "$ehlc" control --seconds 4 --anticipation reference-velocity --anticipation-lead 0.03
grep -q "compensator h\*(y_ref, v_ref, y)" "$work/out" && [ "$(grep "commands" "$work/out")" != "$hash_lockstep" ] ||
  { fail "control --anticipation asks h* as without it"; cat "$work/out"; }
grep -q "compensator h\*(y_ref, v_ref, y), feedback-error learning" "$work/out" ||
  { fail "control --anticipation does not learn by feedback error by default"; cat "$work/out"; }
check "control, anticipating, the recency mean" "$ehlc" control --seconds 4 --anticipation reference-velocity --learning recency-mean
grep -q "compensator h\*(y_ref, v_ref, y), recency-mean learning" "$work/out" ||
  { fail "control --learning recency-mean"; cat "$work/out"; }
grep -q "compensator h\*(y_ref, v, y), recency-mean learning" <("$ehlc" control --seconds 1) ||
  fail "control without anticipation should learn by the recency mean"
expect_error "control, a lead without anticipation" "--anticipation-lead needs --anticipation reference-velocity" \
  "$ehlc" control --anticipation-lead 0.03
check "control, real time with the real-time setup" "$ehlc" control --seconds 1 --mode realtime --rt
grep -q "^wake-up" "$work/out" && grep -q "^rt " "$work/out" || { fail "control realtime report"; cat "$work/out"; }
expect_error "control with a bad mode" "--mode: 'fastest' is not one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'" \
  "$ehlc" control --mode fastest
sed 's/^controller = "indirect"/controller = "indirect"\nruntime = "fastest"/' "$src/scenarios/fig23-25-incomplete-sine.toml" >"$work/bad-runtime.toml"
expect_error "bad runtime" "control.runtime = 'fastest' is not one of 'lockstep', 'single-thread', 'realtime', 'serial-cycle'" \
  "$ehlc" run "$work/bad-runtime.toml" --out "$work/bad-runtime"
[ -e "$work/bad-runtime" ] && fail "a scenario with a bad runtime wrote output"
check "run help" "$ehlc" run --help
grep -qF "default: the embedded scenario fig23-25-incomplete-sine" "$work/out" || { fail "run --help does not name the default"; cat "$work/out"; }

finish "cli: all checks passed"
