#!/usr/bin/env bash
# E1 in real time at time scale 1 (26 s of wall time) completes on this
# machine with no deadline miss.
source "$(dirname "$0")/lib.sh"
"$ROOT/deploy/launch.sh" --scenario "$SCEN/e1_homogeneous.yaml" --out "$WORK/rt" \
  --domain "$1" --clock realtime --time-scale 1 >"$WORK/launch.log" 2>&1 ||
  { tail -n 30 "$WORK/launch.log"; fail "real-time episode failed"; }
"$CHECK" csv-rows "$WORK/rt/trajectory.csv" 130
"$CHECK" json "$WORK/rt/summary.json" partial == false
"$CHECK" json "$WORK/rt/summary.json" deadline_misses == 0
"$CHECK" json "$WORK/rt/summary.json" fallbacks == 0
"$CHECK" json "$WORK/rt/summary.json" collision == false
