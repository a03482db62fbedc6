#!/usr/bin/env bash
# Car 2 is driven by the example external agent (IDL only, no opinion of its
# own); car 1's GiNOD agent models car 2's opinion, and the world records it.
source "$(dirname "$0")/lib.sh"
"$ROOT/deploy/launch.sh" --scenario "$SCEN/e1_homogeneous.yaml" --out "$WORK/ext" \
  --domain "$1" --external 2:0.0 >"$WORK/launch.log" 2>&1 ||
  { tail -n 30 "$WORK/launch.log"; fail "episode with an external agent failed"; }
grep -q "vehicle 2: agent 'car2-external" "$WORK/ext/logs/world.log" ||
  fail "the world did not register car 2 as the external agent"
"$CHECK" json "$WORK/ext/summary.json" collision == false
"$CHECK" json "$WORK/ext/summary.json" fallbacks == 0
"$CHECK" json "$WORK/ext/summary.json" vehicles.1.booth == 2
# the modelled opinion of car 2 is in the record and moves
"$CHECK" csv-varies "$WORK/ext/trajectory.csv" agent2_z1
"$CHECK" csv-varies "$WORK/ext/trajectory.csv" agent2_lambda
