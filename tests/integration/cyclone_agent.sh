#!/usr/bin/env bash
# An agent on another DDS vendor. Lockstep E1 twice, car 1 on og_agent both
# times: car 2 driven by og_external_driver (C++, Fast DDS), then by
# og_cyclone_driver (C, Eclipse Cyclone DDS, agents/cyclone_driver.c, built
# from idl/ alone) with deploy/dds/cyclonedds.xml. Same control law, so the
# two trajectory.csv agree to 1e-9: the world and car 1 took every state,
# announcement and control of the Cyclone agent as they take the Fast DDS
# one's (XCDR1, final types, partitions, QoS of idl/README.md). Skipped where
# og_cyclone_driver is not built (no Cyclone DDS).
#   cyclone_agent.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
CYCLONE="$BIN/agents/og_cyclone_driver"
[ -x "$CYCLONE" ] || skip "og_cyclone_driver is not built (Cyclone DDS not installed: deploy/setup.sh)"
export CYCLONEDDS_URI="file://$ROOT/deploy/dds/cyclonedds.xml"
chk() { "$CHECK" "$@" || fail "og_check $* does not hold"; }

# whatever a run left behind (launch.sh stopped by its timeout leaves the
# world): the processes of its pidfile that still run one of our programs
runs=()
leftovers() {
  local f role pid
  for f in "${runs[@]}"; do
    [ -f "$WORK/$f.pids" ] || continue
    while read -r role pid; do
      case "$(ps -o comm= -p "$pid" 2>/dev/null)" in
        og_world | og_agent | og_external_dri* | og_cyclone_dri*) kill -9 "$pid" 2>/dev/null || true ;;
      esac
    done <"$WORK/$f.pids"
  done
}
trap 'rc=$?; leftovers; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT

# run NAME DRIVER-OPTION: lockstep E1, car 2 on that external driver towards y = 0
run() {
  runs+=("$1")
  local t0=$SECONDS
  timeout -k 5 150 "$ROOT/deploy/launch.sh" --scenario "$SCEN/e1_homogeneous.yaml" \
    --out "$WORK/$1" --domain "$domain" "$2" 2:0.0 --pidfile "$WORK/$1.pids" \
    >"$WORK/$1.log" 2>&1 || { tail -n 30 "$WORK/$1.log"; fail "the episode with $2 failed"; }
  echo "$1: $((SECONDS - t0)) s"
  chk json "$WORK/$1/summary.json" partial == false
  chk json "$WORK/$1/summary.json" collision == false
  chk json "$WORK/$1/summary.json" fallbacks == 0
  chk json "$WORK/$1/summary.json" rejected_samples == 0
  chk json "$WORK/$1/summary.json" vehicles.1.booth == 2
}

run fastdds --external
grep -q "vehicle 2: agent 'car2-external" "$WORK/fastdds/logs/world.log" ||
  fail "the world did not register car 2's og_external_driver"

run cyclone --cyclone-external
log="$WORK/cyclone/logs/car2.log"
grep -q "vehicle 2: agent 'car2-cyclone" "$WORK/cyclone/logs/world.log" ||
  { cat "$log"; fail "the world did not register car 2's og_cyclone_driver"; }
grep -q "og_cyclone_driver: episode finished" "$log" ||
  { cat "$log"; fail "og_cyclone_driver did not see the episode finish"; }
# from its start to its first world state (the transient-local state)
grep "announced after" "$log" | sed 's/^og_cyclone_driver: /Cyclone agent: /'

chk csv-equal "$WORK/fastdds/trajectory.csv" "$WORK/cyclone/trajectory.csv" 1e-9
