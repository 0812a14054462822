#!/usr/bin/env bash
# `ehlc sweep` (issue 15): the CI's 2 x 2 grid (two loads x two accumulator charges, the sine of
# scenarios/eval/sine.toml), its table, CSV and heat map, each point's run; a grid from a TOML
# file's [sweep]; a bad axis refused before anything runs. Usage: sweep_test.sh EHLC SOURCE_DIR
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, finish (tests/lib.sh)
ehlc=$1
src=$2
cd "$work" || exit 1
ln -s "$src/scenarios" scenarios

start=$SECONDS
if ! "$ehlc" sweep --load-kg 0,40 --accumulator-bar 32,40 --temperature-c 25 --reference sine --out sw >log 2>&1; then
  cat log; fail "the 2 x 2 sweep failed"
fi
echo "the 2 x 2 sweep took $((SECONDS - start)) s"
sed 's/^/    /' log
for f in sweep.csv sweep.md heatmap.png .ehlc-output points/p000/default/metrics.json points/p003.toml; do
  [ -e "sw/$f" ] || fail "no sw/$f"
done
python3 - sw/sweep.csv <<'PY' || fail "the table"
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert len(rows) == 4, rows
assert {(r["load_kg"], r["accumulator_bar"]) for r in rows} == {("0", "32"), ("40", "32"), ("0", "40"), ("40", "40")}
for r in rows:
    e, p, off = float(r["error_percent"]), float(r["error_paper_inputs_percent"]), float(r["error_no_learning_percent"])
    # anticipation holds the sine within 2 %, better than the paper's inputs; learning buys a factor
    assert e <= 2.0 and e < p, r
    assert abs(float(r["learning_gain"]) - off / e) < 0.01 and off > e, r
    assert r["unstable"] == "0", r
print("table: 4 points, each within 2 % with anticipation, below the paper's inputs, learning gaining",
      ", ".join(r["learning_gain"] + "x" for r in rows))
PY
grep -q "^| p003 | 40 kg | 40 bar | 25 C | sine 50 mm 0.1 Hz | " sw/sweep.md || fail "sweep.md has no row p003"
grep -q "^sweep     4 points in [0-9.]* s: 4 within 2 % with the default" log || fail "no summary line"
# Each point is a single-thread run of the base's controller at the point's plant.
python3 - sw/points/p001/metrics.json <<'PY' || fail "a point's runs"
import json, sys
runs = {r["name"]: r for r in json.load(open(sys.argv[1]))["runs"]}
assert set(runs) == {"default", "paper-inputs", "no-learning"}, runs.keys()
d = runs["default"]
assert d["runtime"] == "single-thread" and d["load_mass_kg"] == 40.0 and d["accumulator_pa"] == 32e5, d
assert d["anticipation"] == "reference-velocity" and runs["paper-inputs"]["anticipation"] == "none"
assert runs["no-learning"]["learning"] == "off"
# The default learns by feedback error at the speed h* is asked at; the paper's inputs by the recency mean.
assert d["learning"] == "feedback-error" and runs["paper-inputs"]["learning"] == "recency-mean", d["learning"]
PY

# The axes from a file's [sweep]; the flags override it.
cat >grid.toml <<'TOML'
[sweep]
load_kg = [20.0]
accumulator_bar = [36.0]
temperature_c = [35.0]
reference = ["triangle"]
TOML
"$ehlc" sweep --grid grid.toml --no-plots --out sw2 >log2 2>&1 || { cat log2; fail "the sweep of grid.toml failed"; }
grep -q "^| p000 | 20 kg | 36 bar | 35 C | triangle 50 mm 0.1 Hz | " sw2/sweep.md || fail "grid.toml's point"
[ -e sw2/heatmap.png ] && fail "--no-plots wrote a heat map"

# Refused before anything runs, naming what was wrong.
out=$("$ehlc" sweep --load-kg 0,-5 --out sw3 2>&1); rc=$?
[ $rc -eq 1 ] && grep -q "sweep: load_kg = -5 is not a finite number in \[0, 10000\]" <<<"$out" || fail "a negative load: rc $rc: $out"
[ -e sw3 ] && fail "a refused sweep wrote sw3"
printf '[sweep]\nload_kg = [0.0]\nlod = 1\n' >bad.toml
out=$("$ehlc" sweep --grid bad.toml --out sw3 2>&1); rc=$?
[ $rc -eq 1 ] && grep -q "unknown key 'lod'" <<<"$out" || fail "an unknown key: rc $rc: $out"
out=$("$ehlc" sweep scenarios/fig10-inverse-model.toml --out sw3 2>&1); rc=$?
[ $rc -eq 1 ] && grep -q "a sweep's base is a control scenario" <<<"$out" || fail "a model scenario as base: rc $rc: $out"

finish "all checks passed"
