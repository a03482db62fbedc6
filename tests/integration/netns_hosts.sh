#!/usr/bin/env bash
# "World on host A, agents on hosts B and C": three network namespaces joined
# by veth pairs to a bridge that lives in a fourth namespace (a private
# subnet that exists only inside them). A Fast DDS discovery server runs on
# A; the world and each agent in their own namespace complete E1 with the
# single-process simulator's result. Everything made here is removed.
source "$(dirname "$0")/lib.sh"
tag="og$$"
declare -A ipof=([a]=10.77.0.1 [b]=10.77.0.2 [c]=10.77.0.3)
netns_test "$tag" 10.77.0
scenario="$SCEN/e1_homogeneous.yaml"
discovery_server a
netns_world a "$scenario" "$WORK/net" 60
netns_agent b "$scenario" 1
netns_agent c "$scenario" 2
wait_world "$WORLD_PID" "$WORK/world.log"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/net/trajectory.csv" 1e-9
"$CHECK" json "$WORK/net/summary.json" fallbacks == 0
echo "separate hosts: world on ${ipof[a]}, agents on ${ipof[b]} and ${ipof[c]}: E1 reproduced"
