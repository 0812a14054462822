#!/usr/bin/env bash
# The DDS nodes secured (docs/security.md), end to end, with the identities of a test PKI made by
# security/make_test_pki.sh (ctest's fixture, tests/CMakeLists.txt) and EHLC_DDS_SECURITY:
#   - a plant node (plant identity) and `ehlc run --dds` (controller identity) run the default
#     scenario's `learning` run at --time-scale 0.02, stepped, to its end (the grants are enough
#     for the real nodes);
#   - `ehlc echo ehlc_telemetry` as the monitor receives the controller's telemetry meanwhile;
#   - `ehlc axis enable` as the monitor is refused: its writer is not allowed by security.
# Usage: security_nodes_test.sh EHLC_BINARY PKI_DIR DOMAIN. Exit 77 (skipped) when this build
# found no DDS Security plugins, and it says so.
set -u
ehlc=$1
pki=$2
domain=$3
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; wait 2>/dev/null; rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $1"; failures=$((failures + 1)); }
show() { for f in "$@"; do echo "--- $f"; tail -20 "$f"; done; }
limit=40
scale=0.02

as() { local identity=$1; shift; EHLC_DDS_SECURITY="$pki/$identity" "$ehlc" "$@"; }

# A build without the plugins refuses EHLC_DDS_SECURITY with that said: the one reason to skip.
if as monitor topics --domain "$domain" --listen-ms 100 >"$work/probe.log" 2>&1; then :; else
  if grep -q "found no DDS Security plugins" "$work/probe.log"; then
    echo "SKIP: $(cat "$work/probe.log")"
    exit 77
  fi
  fail "ehlc topics as the monitor"; show "$work/probe.log"
fi

as plant plant-node --default-scenario --time-scale $scale --timing stepped --domain "$domain" --max-seconds $limit \
  >"$work/plant.log" 2>&1 &
plant=$!
as monitor echo ehlc_telemetry --domain "$domain" --count 5 --max-seconds $limit >"$work/echo.log" 2>&1 &
echo=$!
as controller run --dds --domain "$domain" --timing stepped --run learning --time-scale $scale --out "$work/dds" \
  --no-plots --max-seconds $limit >"$work/dds.log" 2>&1 || { fail "the secured controller's run"; show "$work/dds.log"; }
wait "$plant" || { fail "the secured plant node"; show "$work/plant.log"; }
wait "$echo" || { fail "ehlc echo as the monitor"; show "$work/echo.log"; }
[ -s "$work/dds/learning/telemetry.csv" ] || fail "the secured run wrote no telemetry.csv"
[ "$(grep -c '^actuator_id=1 tick=' "$work/echo.log")" = 5 ] ||
  { fail "the monitor did not receive 5 telemetry samples"; show "$work/echo.log"; }

if as monitor axis enable --domain "$domain" --timeout 2 >"$work/axis.log" 2>&1; then
  fail "ehlc axis enable as the monitor succeeded"
fi
grep -q "dds_create_writer(topic 'ehlc_axis_request'): Not Allowed By Security" "$work/axis.log" ||
  { fail "ehlc axis enable as the monitor: not refused by security"; show "$work/axis.log"; }

[ $failures -eq 0 ] && echo "ok: the secured nodes ran; the monitor read telemetry and could not enable the axis"
exit $((failures > 0))
