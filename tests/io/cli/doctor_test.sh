#!/usr/bin/env bash
# `ehlc doctor` end to end on this machine: the table and the JSON say the same, the JSON
# parses and holds every item with its fix, the exit code is 6 exactly when an item failed,
# and the items that this script can judge from /proc and /sys itself (the PREEMPT_RT kernel,
# swap, RT throttling, transparent hugepages) agree with it. On a kernel without PREEMPT_RT
# (this CI's VM) the kernel item fails with its fix, so the exit code is 6.
# Usage: doctor_test.sh EHLC_BINARY
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, finish (tests/lib.sh)
ehlc=$1

"$ehlc" doctor >"$work/table" 2>"$work/err"
rc_table=$?
"$ehlc" doctor --json >"$work/json" 2>>"$work/err"
rc_json=$?
cat "$work/table"
[ -s "$work/err" ] && { fail "doctor wrote to standard error"; cat "$work/err"; }
python3 -c 'import json,sys; json.load(sys.stdin)' <"$work/json" || fail "doctor --json is not JSON"

# status of the item NAME in the JSON, or "missing"
status_of() {
  python3 -c 'import json,sys
items = {i["name"]: i for i in json.load(open(sys.argv[1]))["items"]}
print(items[sys.argv[2]]["status"] if sys.argv[2] in items else "missing")' "$work/json" "$1"
}
# the fix of the item NAME
fix_of() {
  python3 -c 'import json,sys
print(next(i["fix"] for i in json.load(open(sys.argv[1]))["items"] if i["name"] == sys.argv[2]))' "$work/json" "$1"
}

# Every item has its four fields, a fix exactly when it is not OK, and the counts add up.
python3 - "$work/json" <<'EOF' || fail "the JSON's items or counts are wrong"
import json, sys
d = json.load(open(sys.argv[1]))
items = d["items"]
assert len(items) >= 17, len(items)
for i in items:
    assert set(i) == {"name", "status", "found", "fix"}, i
    assert i["status"] in ("OK", "WARN", "FAIL"), i
    assert i["found"], i
    assert (i["fix"] == "") == (i["status"] == "OK"), i
for s in ("ok", "warn", "fail"):
    assert d["summary"][s] == sum(1 for i in items if i["status"] == s.upper()), s
EOF
fails=$(python3 -c 'import json,sys; print(json.load(sys.stdin)["summary"]["fail"])' <"$work/json")
summary=$(python3 -c 'import json,sys
s = json.load(sys.stdin)["summary"]
print("doctor: %d OK, %d WARN, %d FAIL" % (s["ok"], s["warn"], s["fail"]))' <"$work/json")
grep -qxF "$summary" "$work/table" || fail "the table's summary is not the JSON's ($summary)"
items=$(python3 -c 'import json,sys; print(len(json.load(sys.stdin)["items"]))' <"$work/json")
[ "$(grep -cE '^(OK|WARN|FAIL) ' "$work/table")" -eq "$items" ] || fail "the table has not one line per item ($items)"
[ "$(grep -c '^      fix: ' "$work/table")" -eq "$(grep -cE '^(WARN|FAIL) ' "$work/table")" ] ||
  fail "the table has not one fix per WARN and FAIL"
want_rc=0
[ "$fails" -gt 0 ] && want_rc=6
[ "$rc_table" -eq "$want_rc" ] || fail "doctor exited $rc_table with $fails FAIL (want $want_rc)"
[ "$rc_json" -eq "$want_rc" ] || fail "doctor --json exited $rc_json with $fails FAIL (want $want_rc)"

# The kernel, judged here from the same two signs.
if [ "$(cat /sys/kernel/realtime 2>/dev/null)" = "1" ] || uname -v | grep -q PREEMPT_RT; then
  [ "$(status_of 'PREEMPT_RT kernel')" != "FAIL" ] || fail "a PREEMPT_RT kernel was failed"
else
  [ "$(status_of 'PREEMPT_RT kernel')" = "FAIL" ] || fail "the kernel without PREEMPT_RT was not failed"
  fix_of 'PREEMPT_RT kernel' | grep -q "PREEMPT_RT kernel" || fail "the kernel item's fix does not say to boot PREEMPT_RT"
  grep -q '^FAIL  PREEMPT_RT kernel' "$work/table" || fail "the table does not show the kernel's FAIL"
  [ "$rc_table" -eq 6 ] || fail "doctor without PREEMPT_RT exited $rc_table (want 6)"
fi
# Swap, RT throttling and transparent hugepages, judged here.
want=OK; [ "$(wc -l </proc/swaps)" -gt 1 ] && want=WARN
[ "$(status_of swap)" = "$want" ] || fail "swap: $(status_of swap), want $want"
want=WARN; [ "$(cat /proc/sys/kernel/sched_rt_runtime_us)" = "-1" ] && want=OK
[ "$(status_of 'RT throttling')" = "$want" ] || fail "RT throttling: $(status_of 'RT throttling'), want $want"
want=OK; grep -qF '[always]' /sys/kernel/mm/transparent_hugepage/enabled 2>/dev/null && want=WARN
[ "$(status_of 'transparent hugepages')" = "$want" ] ||
  fail "transparent hugepages: $(status_of 'transparent hugepages'), want $want"

# A fast CPU the machine does not have fails the CPUs item; a negative one is refused.
"$ehlc" doctor --fast-cpu 1000 --json >"$work/json" 2>&1
rc=$?
[ "$rc" -eq 6 ] || fail "doctor --fast-cpu 1000 exited $rc (want 6)"
[ "$(status_of CPUs)" = "FAIL" ] || fail "a fast CPU 1000 did not fail the CPUs item"
"$ehlc" doctor --fast-cpu -1 >"$work/out" 2>&1
rc=$?
{ [ "$rc" -ne 0 ] && [ "$rc" -ne 6 ]; } || fail "doctor --fast-cpu -1 exited $rc (want CLI11's refusal)"

finish "cli doctor: all checks passed"
