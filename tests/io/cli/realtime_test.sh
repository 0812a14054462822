#!/usr/bin/env bash
# The real-time setup of `ehlc control --rt` (docs/runtime.md): as root, the report, with its
# "applied" lines, comes before the run's results; unprivileged (setpriv drops CAP_SYS_NICE and
# CAP_IPC_LOCK, no memlock limit), --require-rt refuses with exit 7, names what was refused and
# commands nothing. The plant node's the same (issue 30): as root its loop at SCHED_FIFO 62 and
# Cyclone's receive threads at 65, reported before it waits for a controller; unprivileged,
# --require-rt exits 7 before it serves anything. Usage: realtime_test.sh EHLC_BINARY DDS_DOMAIN
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
ehlc=$1
domain=$2
export EHLC_DDS_TAG="ehlc-realtime-test-$$"  # nothing else on the host joins the plant node's domain
chmod 755 "$work"  # the unprivileged run's working directory
show_lines=+1  # show: the whole file
command -v setpriv >/dev/null || { echo "setpriv (util-linux) not found"; exit 1; }

if [ "$(id -u)" -eq 0 ]; then
  (cd "$work" && "$ehlc" control --rt --seconds 1) >"$work/root.log" 2>&1
  rc=$?
  [ "$rc" -eq 0 ] || fail "ehlc control --rt as root exited $rc"
  first_applied=$(grep -n '^rt          applied: process: ' "$work/root.log" | head -1 | cut -d: -f1)
  results=$(grep -n '^commands    hash ' "$work/root.log" | head -1 | cut -d: -f1)
  banner=$(grep -n '^ehlc control: ' "$work/root.log" | head -1 | cut -d: -f1)
  if [ -z "$first_applied" ] || [ -z "$results" ] || [ -z "$banner" ] || [ "$first_applied" -ge "$banner" ] ||
     [ "$banner" -ge "$results" ]; then
    fail "as root the process's report (applied lines) does not come before the run"
  fi
  grep -q '^rt          applied: process: mlockall' "$work/root.log" || fail "as root mlockall is not applied"
  grep -q '^rt          applied: fast thread: SCHED_FIFO priority 80' "$work/root.log" ||
    fail "as root the fast thread's SCHED_FIFO is not applied"
  show "$work/root.log"
  (cd "$work" && "$ehlc" plant-node --rt --require-rt --timing realtime --domain "$domain" --max-seconds 1) \
    >"$work/plant-root.log" 2>&1
  rc=$?
  [ "$rc" -eq 0 ] || fail "ehlc plant-node --require-rt as root exited $rc"
  for line in 'process: mlockall' 'plant loop: SCHED_FIFO priority 62' "Cyclone's receive threads: SCHED_FIFO priority 65"; do
    grep -q "^rt          applied: $line" "$work/plant-root.log" || fail "as root the plant node did not apply $line"
  done
  applied=$(grep -n '^rt          applied: plant loop' "$work/plant-root.log" | head -1 | cut -d: -f1)
  waiting=$(grep -n '^plant     axis 1: waiting for a controller' "$work/plant-root.log" | head -1 | cut -d: -f1)
  if [ -z "$applied" ] || [ -z "$waiting" ] || [ "$applied" -ge "$waiting" ]; then
    fail "the plant node's report does not come before it waits for a controller"
  fi
  show "$work/plant-root.log"
else
  echo "not root: the privileged half is skipped"
fi

# Unprivileged: nobody, no capabilities, SYS_NICE and IPC_LOCK out of the bounding set, and no
# memlock allowance (an unprivileged mlockall within RLIMIT_MEMLOCK would succeed).
(
  cd "$work" || exit 99
  ulimit -l 0
  setpriv --reuid=65534 --regid=65534 --clear-groups --inh-caps=-all --bounding-set=-sys_nice,-ipc_lock \
    "$ehlc" control --rt --require-rt --seconds 1
) >"$work/user.log" 2>&1
rc=$?
[ "$rc" -eq 7 ] || fail "ehlc control --require-rt unprivileged exited $rc, not 7"
grep -q '^ehlc: error: real-time setup required (--require-rt), refused:.*mlockall' "$work/user.log" ||
  fail "the refusal does not name mlockall"
grep -q '^rt          NOT applied: process: mlockall' "$work/user.log" || fail "no report before the refusal"
if grep -qE '^(ehlc control: |commands    hash|stop        )' "$work/user.log"; then
  fail "the refused run started or commanded"
fi
show "$work/user.log"

(
  cd "$work" || exit 99
  ulimit -l 0
  setpriv --reuid=65534 --regid=65534 --clear-groups --inh-caps=-all --bounding-set=-sys_nice,-ipc_lock \
    "$ehlc" plant-node --require-rt --timing realtime --domain "$domain" --max-seconds 1
) >"$work/plant-user.log" 2>&1
rc=$?
[ "$rc" -eq 7 ] || fail "ehlc plant-node --require-rt unprivileged exited $rc, not 7"
grep -q '^ehlc: error: real-time setup required (--require-rt), refused:.*mlockall' "$work/plant-user.log" ||
  fail "the plant node's refusal does not name mlockall"
grep -q '^plant     axis 1: waiting for a controller' "$work/plant-user.log" &&
  fail "the refused plant node went on to wait for a controller"
show "$work/plant-user.log"

finish "PASS"
