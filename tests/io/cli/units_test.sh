#!/usr/bin/env bash
# The shipped systemd units (io/cli/systemd/*.service): each, with the build's binary in
# ExecStart= and as instance 1, passes `systemd-analyze verify` without a word (it exits 0 on a
# key it ignores, so its output counts as a failure too), and docs/deploy.md shows each as it is.
# Usage: units_test.sh EHLC_BINARY SOURCE_DIR SYSTEMD_ANALYZE
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
ehlc=$1
src=$2
analyze=$3

units=("$src"/io/cli/systemd/*.service)
[ "${#units[@]}" -ge 2 ] || fail "no units in io/cli/systemd/ (found ${#units[@]})"
for unit in "${units[@]}"; do
  name=$(basename "$unit")
  instance=${name/@./@1.}
  grep -q "^ExecStart=/usr/local/bin/ehlc " "$unit" || fail "$name: ExecStart= does not start /usr/local/bin/ehlc"
  sed "s#/usr/local/bin/ehlc #$ehlc #" "$unit" >"$work/$instance"
  if ! "$analyze" verify "$work/$instance" >"$work/verify.log" 2>&1 || [ -s "$work/verify.log" ]; then
    fail "$name: systemd-analyze verify"
    show "$work/verify.log"
  fi
  # The page shows the file itself, every line in order, under its install path.
  python3 - "$unit" "$src/docs/deploy.md" <<'PY' || fail "$name: docs/deploy.md does not show it as shipped"
import sys
unit, page = open(sys.argv[1]).read(), open(sys.argv[2]).read()
name = sys.argv[1].rsplit("/", 1)[1]
sys.exit(0 if f"# /etc/systemd/system/{name}\n{unit}```" in page else 1)
PY
  echo "$name: verified as $instance"
done

# The check itself: a unit whose command is not there, or with a key systemd ignores, fails it.
sed "s#^ExecStart=/usr/local/bin/ehlc #ExecStart=$work/no-such-ehlc #" "${units[0]}" >"$work/missing@1.service"
"$analyze" verify "$work/missing@1.service" >"$work/missing.log" 2>&1 && [ ! -s "$work/missing.log" ] &&
  fail "systemd-analyze verify passed a unit whose binary is missing"
sed "s#/usr/local/bin/ehlc #$ehlc #; s/^TimeoutStopSec=.*/TimeoutStopSec=ten/" "${units[0]}" >"$work/typo@1.service"
"$analyze" verify "$work/typo@1.service" >"$work/typo.log" 2>&1
[ -s "$work/typo.log" ] || fail "systemd-analyze verify said nothing of TimeoutStopSec=ten"

finish "units: ${#units[@]} shipped units verified"
