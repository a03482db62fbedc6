#!/usr/bin/env bash
# "World on host A, agents on hosts B and C": three network namespaces joined
# by veth pairs to a bridge that lives in a fourth namespace (a private
# subnet that exists only inside them). A Fast DDS discovery server runs on
# A; the world and each agent in their own namespace complete E1 with the
# single-process simulator's result. Everything made here is removed.
source "$(dirname "$0")/lib.sh"
[ "$(id -u)" -eq 0 ] || skip "network namespaces need root (running as uid $(id -u))"
command -v ip >/dev/null || skip "iproute2 (ip) is not installed"
command -v fastdds >/dev/null || skip "fastdds (fastdds-tools) is not installed"
tag="og$$"
declare -A ipof=([a]=10.77.0.1 [b]=10.77.0.2 [c]=10.77.0.3)
pids=()
cleanup_net() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.2
  delete_hosts "$tag"
}
trap 'rc=$?; cleanup_net; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
make_hosts "$tag" 10.77.0

scenario="$SCEN/e1_homogeneous.yaml"
ds="${ipof[a]}:11811"
ip netns exec "${tag}a" fastdds discovery -i 0 -l "${ipof[a]}" -p 11811 >"$WORK/ds.log" 2>&1 &
pids+=($!)
sleep 0.5
ip netns exec "${tag}a" "$WORLD" --scenario "$scenario" --out "$WORK/net" \
  --discovery-server "$ds" --join-timeout 60 >"$WORK/world.log" 2>&1 &
world=$!
pids+=($world)
ip netns exec "${tag}b" "$AGENT" --scenario "$scenario" --vehicle 1 --discovery-server "$ds" \
  >"$WORK/car1.log" 2>&1 &
pids+=($!)
ip netns exec "${tag}c" "$AGENT" --scenario "$scenario" --vehicle 2 --discovery-server "$ds" \
  >"$WORK/car2.log" 2>&1 &
pids+=($!)
wait_world "$world" "$WORK/world.log"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/net/trajectory.csv" 1e-9
"$CHECK" json "$WORK/net/summary.json" fallbacks == 0
echo "separate hosts: world on ${ipof[a]}, agents on ${ipof[b]} and ${ipof[c]}: E1 reproduced"
