#!/usr/bin/env bash
# Checkpoints of a run's learning (issue 14, io/files/checkpoint.h): --checkpoint, --checkpoint-every,
# --resume. Usage: checkpoint_test.sh CASE EHLC_BINARY, one ctest test per case:
#
#   killed   a long `ehlc control` SIGKILLed mid-run leaves a whole checkpoint: it loads, its
#            sidecar's CRC is the model's, its version a snapshot the run published (lockstep,
#            whose snapshots are the schedule's on a loaded machine too; the saver is the same)
#   resume   a run resumed from a checkpoint starts from exactly its model (a --no-learn run's
#            own starting checkpoint is the same file) and learns on: fewer null rules and a
#            smaller error than a fresh start; the versions add up; a bad file is refused
#   run      `ehlc run`: one run checkpointed and resumed (metrics.json says from what), and
#            --checkpoint without a single run refused before anything runs
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
case=$1
ehlc=$2
show() { sed 's/^/    /' "$1"; }  # indented, whole
# side FILE KEY: a field of the sidecar's record of the model beside it; crc_agrees FILE: there is
# one. The record is the sidecar's own or, after a save cut between its two renames, its
# `previous` (io/files/src/checkpoint.cpp): the one whose CRC is the model file's (its last four bytes,
# little-endian).
record='import json,sys
b=open(sys.argv[1],"rb").read(); j=json.load(open(sys.argv[1]+".json")); crc=int.from_bytes(b[-4:],"little")
r=next((x for x in (j, j.get("previous")) if x is not None and x["model_crc32"]==crc), None)'
side() { python3 -c "$record"'
print(r[sys.argv[2]])' "$1" "$2"; }
crc_agrees() { python3 -c "$record"'
sys.exit(0 if r is not None else 1)' "$1"; }
# "tracking    RMS error over the second half 1.23 mm (...)": the mm figure.
rms_mm() { sed -n 's/^tracking *RMS error over the second half \([0-9.]*\) mm.*/\1/p' "$1"; }

case "$case" in
  killed)
    # 2000 s of plant time: about a minute here, killed long before its end.
    "$ehlc" control --seconds 2000 --checkpoint "$work/c.ehlc" --checkpoint-every 0.05 >"$work/killed.log" 2>&1 &
    pid=$!
    # Killed once it has saved a few snapshots, at no chosen moment of a save.
    for _ in $(seq 200); do
      v=$(side "$work/c.ehlc" version 2>/dev/null || echo 0)
      [ "$v" -ge 5 ] 2>/dev/null && break
      kill -0 $pid 2>/dev/null || break
      sleep 0.05
    done
    sleep 0.$((RANDOM % 5))
    kill -0 $pid 2>/dev/null || { fail "the run ended before it was killed"; show "$work/killed.log"; }
    kill -KILL $pid
    wait $pid 2>/dev/null
    "$ehlc" model info "$work/c.ehlc" >"$work/info.log" 2>&1 || { fail "the killed run's checkpoint does not load"; show "$work/info.log"; }
    crc_agrees "$work/c.ehlc" || fail "the sidecar does not describe the model beside it"
    v=$(side "$work/c.ehlc" version)
    [ "$v" -ge 5 ] || fail "the last checkpoint is of snapshot $v, not at least 5"
    [ "$(side "$work/c.ehlc" run)" = control ] || fail "the sidecar's run is not 'control'"
    # It is a published snapshot: its activation tick is the schedule's for its version (B = L = 200).
    [ "$(side "$work/c.ehlc" activation_tick)" -eq $((200 * v + 199)) ] || fail "snapshot $v's activation tick"
    ;;

  resume)
    "$ehlc" control --seconds 12 --checkpoint "$work/a.ehlc" >"$work/a.log" 2>&1 || { fail "the first run"; show "$work/a.log"; }
    grep -q "^checkpoint  .* saves to $work/a.ehlc" "$work/a.log" || { fail "no checkpoint report"; show "$work/a.log"; }
    va=$(side "$work/a.ehlc" total_version)
    [ "$va" -ge 50 ] || fail "a 12 s run's last checkpoint is version $va"
    # Its starting model, checkpointed at once, is the file it resumed from.
    "$ehlc" control --seconds 0.5 --no-learn --resume "$work/a.ehlc" --checkpoint "$work/start.ehlc" >"$work/start.log" 2>&1 ||
      { fail "the --no-learn resumed run"; show "$work/start.log"; }
    cmp -s "$work/a.ehlc" "$work/start.ehlc" || fail "the resumed run's starting model is not the checkpoint"
    grep -q "^resume      from $work/a.ehlc: version $va of run 'control' ($va in all)" "$work/start.log" ||
      { fail "no resume line"; show "$work/start.log"; }
    # Learning carries on: 4 s from the checkpoint against 4 s from scratch.
    "$ehlc" control --seconds 4 --checkpoint "$work/fresh.ehlc" >"$work/fresh.log" 2>&1 || { fail "the fresh run"; show "$work/fresh.log"; }
    "$ehlc" control --seconds 4 --resume "$work/a.ehlc" --checkpoint "$work/b.ehlc" >"$work/b.log" 2>&1 ||
      { fail "the resumed run"; show "$work/b.log"; }
    nf=$(side "$work/fresh.ehlc" null_rules)
    nb=$(side "$work/b.ehlc" null_rules)
    na=$(side "$work/a.ehlc" null_rules)
    echo "  null rules: fresh 4 s $nf, the checkpoint (12 s) $na, resumed + 4 s $nb"
    echo "  RMS error, second half: fresh $(rms_mm "$work/fresh.log") mm, resumed $(rms_mm "$work/b.log") mm"
    [ "$nb" -le "$na" ] || fail "the resumed run has more null rules ($nb) than its checkpoint ($na)"
    [ "$nb" -lt "$nf" ] || fail "the resumed run has no fewer null rules ($nb) than a fresh start ($nf)"
    python3 -c 'import sys; sys.exit(0 if float(sys.argv[1]) < float(sys.argv[2]) else 1)' \
      "$(rms_mm "$work/b.log")" "$(rms_mm "$work/fresh.log")" || fail "the resumed run tracks no better than a fresh start"
    vb=$(side "$work/b.ehlc" version)
    [ "$(side "$work/b.ehlc" total_version)" -eq $((va + vb)) ] || fail "the versions do not add up: $va + $vb"
    # A file that is no model, and --resume with --model: refused, nothing run.
    echo "not a model" >"$work/bad.ehlc"
    "$ehlc" control --seconds 1 --resume "$work/bad.ehlc" >"$work/bad.log" 2>&1 && fail "a bad checkpoint was accepted"
    grep -q "^ehlc: error: $work/bad.ehlc" "$work/bad.log" || { fail "the error does not name the file"; show "$work/bad.log"; }
    grep -q "^commands" "$work/bad.log" && fail "a run with a bad checkpoint ran"
    "$ehlc" control --resume "$work/a.ehlc" --model "$work/a.ehlc" >"$work/both.log" 2>&1 && fail "--resume with --model accepted"
    ;;

  run)
    quick() { "$ehlc" run --time-scale 0.05 --no-plots "$@"; }
    quick --out "$work/all" --checkpoint "$work/c.ehlc" >"$work/all.log" 2>&1 && fail "--checkpoint of four runs accepted"
    grep -q "takes one run; choose it with --run (the runs: learning, no-learning" "$work/all.log" ||
      { fail "the refusal does not name the runs"; show "$work/all.log"; }
    [ -e "$work/all" ] && fail "a refused run wrote its directory"
    quick --out "$work/one" --run no-learning --checkpoint "$work/c.ehlc" >"$work/nl.log" 2>&1 && fail "--checkpoint of a run that does not learn"
    quick --out "$work/one" --run learning --checkpoint "$work/c.ehlc" --checkpoint-every 0.05 >"$work/one.log" 2>&1 ||
      { fail "the checkpointed run"; show "$work/one.log"; }
    grep -q "^checkpoint learning: .* saves to $work/c.ehlc" "$work/one.log" || { fail "no checkpoint report"; show "$work/one.log"; }
    crc_agrees "$work/c.ehlc" || fail "the sidecar does not describe the model"
    [ "$(side "$work/c.ehlc" run)" = fig23-25-incomplete-sine/learning ] || fail "the sidecar's run"
    cmp -s "$work/c.ehlc" "$work/one/learning/final-model.ehlc" && echo "  the last checkpoint is the final model"
    quick --out "$work/res" --run learning --resume "$work/c.ehlc" >"$work/res.log" 2>&1 || { fail "the resumed run"; show "$work/res.log"; }
    grep -q "^resume    learning: from $work/c.ehlc: version" "$work/res.log" || { fail "no resume line"; show "$work/res.log"; }
    python3 -c 'import json,sys; m=json.load(open(sys.argv[1])); sys.exit(0 if m["resumed_from"]["path"]==sys.argv[2] else 1)' \
      "$work/res/learning/metrics.json" "$work/c.ehlc" || fail "metrics.json does not say what it resumed from"
    ;;
  *) unknown_case "$case" ;;
esac
finish "PASS: $case"
