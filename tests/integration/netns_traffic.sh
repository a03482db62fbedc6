#!/usr/bin/env bash
# Sixteen cars over five "hosts": network namespaces joined by veth pairs to
# a bridge in a sixth (a private subnet that exists only inside them). Host
# A runs a Fast DDS discovery server and the world; hosts B to E run four
# agents each. The episode (sixteen_cars_four_booths_robust.yaml, interaction
# groups) has every step once, and its record equals the lockstep run of the
# same processes in one namespace (over loopback) to the bit, and og_sim's
# to 1e-9.
#   netns_traffic.sh DOMAIN   (the domain of the one-namespace run)
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/sixteen_cars_four_booths_robust.yaml"
cars=16
steps=$(sed -n 's/^steps: *\([0-9]*\).*/\1/p' "$scenario")
[ -n "$steps" ] || fail "no steps in $scenario"

tag="og$$"
HOSTS=(a b c d e)
netns_test "$tag" 10.79.0

# the same processes in one namespace first: the record to match
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/one" --domain "$domain" \
  >"$WORK/one.log" 2>&1 || { tail -n 30 "$WORK/one.log"; fail "the one-namespace run failed"; }

discovery_server a
netns_world a "$scenario" "$WORK/net" 120
for v in $(seq "$cars"); do
  netns_agent "${HOSTS[$(((v - 1) / 4 + 1))]}" "$scenario" "$v"  # cars 1-4 on b, 5-8 on c, ...
done
wait_world "$WORLD_PID" "$WORK/world.log"
"$CHECK" csv-rows "$WORK/net/trajectory.csv" "$steps"
"$CHECK" csv-equal "$WORK/one/trajectory.csv" "$WORK/net/trajectory.csv" 0
# and both are the single-process simulator's episode
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/net/trajectory.csv" 1e-9
for f in fallbacks rejected_samples deadline_misses; do
  "$CHECK" json "$WORK/net/summary.json" "$f" == 0
done
"$CHECK" json "$WORK/net/summary.json" passed_all == true
"$CHECK" json "$WORK/net/summary.json" collision == false
echo "sixteen cars: world on 10.79.0.1, four agents on each of 10.79.0.2 to .5: the one-namespace record"
