# shellcheck shell=bash
# The preamble and helpers the shell tests share (tests/io/cli/*.sh, tests/io/nodes/*.sh,
# tests/golden/check_golden.sh). Sourced first thing by each, before it reads its arguments:
#
#   # shellcheck source=../lib.sh
#   . "$(dirname "$0")/../lib.sh"
#
# (ctest runs each script by its absolute path, from the build tree: the lib is found beside the
# script's folder whatever the working directory.) It gives the script:
#   set -u, and $work    a scratch directory, removed when the script exits
#   on_exit COMMAND...   more cleanup, run at the exit before $work is removed, in the order added
#                        (a script does not set its own EXIT trap: it would replace the lib's)
#   kill_jobs [--cont]   the cleanup of a script that starts processes: its background jobs
#                        killed and waited for; --cont continues a stopped (SIGSTOP) one first,
#                        or its SIGTERM would wait for ever
#   $failures, fail MESSAGE...  a failed check, counted and said ("FAIL: MESSAGE")
#   show FILE...         the last $show_lines (default 20; +1: all) lines of each, headed by its name
#                        (a script may define its own show after sourcing this)
#   check WHAT COMMAND...               the command must succeed (its output in $work/out)
#   expect_error WHAT PATTERN COMMAND...  the command must fail and print PATTERN ($work/out)
#   json FILE EXPR       EXPR of the JSON in FILE, as d (python3: print(eval(EXPR)))
#   unknown_case CASE    the answer to an unknown case: exit 2
#   finish [MESSAGE]     the end: MESSAGE and exit 0 without failures, else their count and exit 1
#                        (not the count itself, which would wrap at 256 and read 77 as a skip)
set -u
work=$(mktemp -d)
failures=0
cleanup_hooks=()
show_lines=20

on_exit() { cleanup_hooks+=("$*"); }
_lib_cleanup() {
  local hook
  for hook in "${cleanup_hooks[@]}"; do eval "$hook"; done
  rm -rf "$work"
}
trap _lib_cleanup EXIT

kill_jobs() {
  # shellcheck disable=SC2046  # one pid a word
  [ "${1:-}" = --cont ] && kill -CONT $(jobs -p) 2>/dev/null
  # shellcheck disable=SC2046
  kill $(jobs -p) 2>/dev/null
  wait 2>/dev/null
}

fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
show() {
  local f
  for f in "$@"; do echo "--- $f"; tail -n "$show_lines" "$f"; done
}

check() {
  local what=$1; shift
  if ! "$@" >"$work/out" 2>&1; then fail "$what"; cat "$work/out"; fi
}
expect_error() {
  local what=$1 pattern=$2; shift 2
  if "$@" >"$work/out" 2>&1; then fail "$what (succeeded)"; return; fi
  grep -qF -- "$pattern" "$work/out" || { fail "$what: expected '$pattern' in:"; cat "$work/out"; }
}

json() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))" "$@"; }

unknown_case() { echo "unknown case $1"; exit 2; }

finish() {
  if [ "$failures" -eq 0 ]; then
    [ $# -eq 0 ] || echo "$*"
    exit 0
  fi
  echo "$failures failure(s)"
  exit 1
}
