#!/usr/bin/env bash
# The DDS nodes secured (docs/security.md), end to end, with the identities of a test PKI made by
# security/make_test_pki.sh (ctest's fixture, tests/CMakeLists.txt) and EHLC_DDS_SECURITY:
#   nodes           a plant node (plant identity) and `ehlc run --dds` (controller identity) run
#                   the default scenario's `learning` run at --time-scale 0.02, stepped, to its
#                   end (the grants are enough for the real nodes); `ehlc echo ehlc_telemetry` as
#                   the monitor receives the controller's telemetry meanwhile; `ehlc axis enable`
#                   as the monitor is refused: its writer is not allowed by security
#   state-intruder  the same run beside a second participant holding the granted plant identity
#                   (ehlc_test_state_intruder) that writes plausible states for the axis numbered
#                   above the plant's: security admits it (its writer matches the controller's
#                   reader), the controller's binding refuses it, naming it, and the run's command
#                   hash is the offline run's
#   hosts           the plant node and the controller in network namespaces of their own over a
#                   veth pair, each configured for its end of it, the plant in a time namespace
#                   two hours ahead: stepped the offline run's hash, real time to its end (issue 30)
# Usage: security_nodes_test.sh CASE EHLC_BINARY PKI_DIR DOMAIN [INTRUDER_BINARY]. Exit 77
# (skipped) when this build found no DDS Security plugins, and it says so.
# shellcheck source-path=SCRIPTDIR source=../../lib.sh
. "$(dirname "$0")/../../lib.sh"  # $work, fail, show, finish (tests/lib.sh)
on_exit kill_jobs
case=$1
ehlc=$2
pki=$3
domain=$4
intruder_binary=${5:-}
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

# plant_node: the secured plant node serving the default scenario, stepped, in the background.
plant_node() {
  as plant plant-node --default-scenario --time-scale $scale --timing stepped --domain "$domain" --max-seconds $limit \
    >"$work/plant.log" 2>&1 &
  plant=$!
}
# controller: the secured controller's `learning` run, to its end.
controller() {
  as controller run --dds --domain "$domain" --timing stepped --run learning --time-scale $scale --out "$work/dds" \
    --no-plots --max-seconds $limit >"$work/dds.log" 2>&1 || { fail "the secured controller's run"; show "$work/dds.log"; }
  wait "$plant" || { fail "the secured plant node"; show "$work/plant.log"; }
  [ -s "$work/dds/learning/telemetry.csv" ] || fail "the secured run wrote no telemetry.csv"
}

case "$case" in
  nodes)
    plant_node
    as monitor echo ehlc_telemetry --domain "$domain" --count 5 --max-seconds $limit >"$work/echo.log" 2>&1 &
    echo=$!
    controller
    wait "$echo" || { fail "ehlc echo as the monitor"; show "$work/echo.log"; }
    [ "$(grep -c '^actuator_id=1 tick=' "$work/echo.log")" = 5 ] ||
      { fail "the monitor did not receive 5 telemetry samples"; show "$work/echo.log"; }
    if as monitor axis enable --domain "$domain" --timeout 2 >"$work/axis.log" 2>&1; then
      fail "ehlc axis enable as the monitor succeeded"
    fi
    grep -q "dds_create_writer(topic 'ehlc_axis_request'): Not Allowed By Security" "$work/axis.log" ||
      { fail "ehlc axis enable as the monitor: not refused by security"; show "$work/axis.log"; }
    finish "ok: the secured nodes ran; the monitor read telemetry and could not enable the axis"
    ;;
  state-intruder)
    "$ehlc" run --run learning --time-scale $scale --out "$work/local" --no-plots >"$work/local.log" 2>&1 ||
      { fail "the offline run"; show "$work/local.log"; }
    EHLC_DDS_SECURITY="$pki/plant" "$intruder_binary" --domain "$domain" --max-seconds $limit >"$work/intruder.log" 2>&1 &
    intruder=$!
    plant_node
    controller
    kill -TERM "$intruder"
    wait "$intruder" || { fail "the intruder"; show "$work/intruder.log"; }
    grep "refused: the axis is bound to the plant of run 1" "$work/dds.log" ||
      { fail "the controller did not name the second plant identity's writer"; show "$work/dds.log"; }
    python3 - "$work/intruder.log" "$work/dds/learning/metrics.json" "$work/local/learning/metrics.json" <<'EOF' ||
import json, re, sys
said = open(sys.argv[1]).read()
m = re.search(r"wrote ([0-9]+) states; its writer matched at most ([0-9]+) readers of other participants", said)
dds, local = json.load(open(sys.argv[2])), json.load(open(sys.argv[3]))
written, admitted = int(m.group(1)), int(m.group(2))
foreign = dds["dds"]["states_foreign"]
print(f"the plant identity's second writer: {written} states written, matched by {admitted} reader(s) of other "
      f"participants (security admitted it), {foreign} refused by the binding; command hash "
      f"{dds['command_hash']} over DDS, {local['command_hash']} offline")
ok = written > 100 and admitted >= 1 and foreign > 100 and dds["dds"]["foreign_state_writers"] == 1
sys.exit(0 if ok and dds["command_hash"] == local["command_hash"] else 1)
EOF
      { fail "security admitted the second plant writer, but the binding did not keep it out (or it never wrote)"
        show "$work/intruder.log" "$work/dds.log"; }
    finish "ok: security admitted a second writer of the plant's identity; the binding refused it"
    ;;
  hosts)
    # Two hosts, as far as one machine can be: the plant node and the controller each in a
    # network namespace of its own, joined by a veth pair (10.231.0.1 and .2), each with a
    # Cyclone configuration naming its end of it instead of loopback, Security on; the plant
    # node also in a time namespace of its own (CLOCK_MONOTONIC two hours ahead). Stepped, the run
    # is the in-process run's, command hash for command hash; in real time it runs to its end
    # (the controller follows the plant's arrivals; no figure sets one clock against the other).
    if ! command -v ip >/dev/null || ! command -v unshare >/dev/null; then echo "SKIP: ip or unshare not found"; exit 77; fi
    if ! unshare --time --fork --monotonic 7200 true 2>"$work/timens.log"; then
      echo "SKIP: no time namespaces here: $(cat "$work/timens.log")"
      exit 77
    fi
    p_ns="ehlc-p-$$" c_ns="ehlc-c-$$"
    if ! ip netns add "$p_ns" 2>"$work/netns.log" || ! ip netns add "$c_ns" 2>>"$work/netns.log"; then
      echo "SKIP: no network namespaces here: $(cat "$work/netns.log")"
      ip netns del "$p_ns" 2>/dev/null
      exit 77
    fi
    cleanup_namespaces() {  # the processes in them first (unshare's child is not this script's job)
      local ns
      for ns in "$p_ns" "$c_ns"; do ip netns pids "$ns" 2>/dev/null | xargs -r kill -KILL 2>/dev/null; done
      ip link del "ehp$$" 2>/dev/null  # still here if it never moved
      ip netns del "$p_ns" 2>/dev/null
      ip netns del "$c_ns" 2>/dev/null
    }
    on_exit cleanup_namespaces
    ip link add "ehp$$" type veth peer name "ehc$$" &&
      ip link set "ehp$$" netns "$p_ns" name ehlcp0 && ip link set "ehc$$" netns "$c_ns" name ehlcc0 &&
      ip -n "$p_ns" addr add 10.231.0.1/24 dev ehlcp0 && ip -n "$c_ns" addr add 10.231.0.2/24 dev ehlcc0 &&
      ip -n "$p_ns" link set ehlcp0 up && ip -n "$c_ns" link set ehlcc0 up &&
      ip -n "$p_ns" link set lo up && ip -n "$c_ns" link set lo up || { fail "the veth pair"; finish; }
    config() {  # config INTERFACE PEER: loopback.xml's, on the veth end
      cat >"$work/$1.xml" <<XML
<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">
  <General><Interfaces><NetworkInterface name="$1"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer Address="$2"/></Peers></Discovery>
</Domain></CycloneDDS>
XML
    }
    config ehlcp0 10.231.0.2
    config ehlcc0 10.231.0.1
    on_plant_host() {
      ip netns exec "$p_ns" env CYCLONEDDS_URI="file://$work/ehlcp0.xml" EHLC_DDS_SECURITY="$pki/plant" \
        unshare --time --fork --monotonic 7200 "$ehlc" "$@"
    }
    on_controller_host() {
      ip netns exec "$c_ns" env CYCLONEDDS_URI="file://$work/ehlcc0.xml" EHLC_DDS_SECURITY="$pki/controller" "$ehlc" "$@"
    }
    ahead=$(ip netns exec "$p_ns" unshare --time --fork --monotonic 7200 python3 -c "import time; print(time.monotonic())")
    python3 -c "import sys, time; sys.exit(0 if abs(float(sys.argv[1]) - time.monotonic() - 7200) < 60 else 1)" "$ahead" ||
      fail "the plant's time namespace is not two hours ahead ($ahead)"
    src=$(cd "$(dirname "$0")/../../.." && pwd)
    stepped="$src/tests/io/nodes/scenarios/stepped-noisy.toml"
    "$ehlc" run "$stepped" --run learning --out "$work/local" --no-plots >"$work/local.log" 2>&1 ||
      { fail "the offline run"; show "$work/local.log"; }
    on_plant_host plant-node "$stepped" --timing stepped --domain "$domain" --max-seconds $limit >"$work/plant.log" 2>&1 &
    plant=$!
    on_controller_host run "$stepped" --dds --timing stepped --run learning --domain "$domain" --max-seconds $limit \
      --out "$work/dds" --no-plots >"$work/dds.log" 2>&1 || { fail "the stepped run across the veth"; show "$work/dds.log" "$work/plant.log"; }
    wait "$plant" || { fail "the stepped plant node across the veth"; show "$work/plant.log"; }
    a=$(json "$work/local/learning/metrics.json" "d['command_hash']")
    b=$(json "$work/dds/learning/metrics.json" "d['command_hash']")
    echo "stepped across the veth, the plant two hours ahead: command hash $b, in process $a"
    [ -n "$a" ] && [ "$a" = "$b" ] || fail "the stepped run across the veth is not the in-process run"
    grep -q "warning" "$work/dds.log" "$work/plant.log" && { fail "a node warned (secured, it should not)"; show "$work/dds.log" "$work/plant.log"; }
    realtime="$src/tests/io/nodes/scenarios/state-loss.toml"
    on_plant_host plant-node "$realtime" --timing realtime --watchdog-periods 100 --domain "$domain" \
      --max-seconds $limit >"$work/plant-rt.log" 2>&1 &
    plant=$!
    on_controller_host run "$realtime" --dds --timing realtime --run learning --domain "$domain" --max-seconds $limit \
      --out "$work/rt" --no-plots >"$work/rt.log" 2>&1 || { fail "the real-time run across the veth"; show "$work/rt.log" "$work/plant-rt.log"; }
    wait "$plant" || { fail "the real-time plant node across the veth"; show "$work/plant-rt.log"; }
    grep -q "trip:" "$work/rt.log" && { fail "the real-time run across the veth tripped"; show "$work/rt.log"; }
    grep "^dds  " "$work/rt.log" | head -3
    finish "ok: across a veth pair, secured, the plant's clock two hours ahead: stepped the in-process run, real time to its end"
    ;;
  *) unknown_case "$case" ;;
esac
