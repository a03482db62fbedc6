#!/usr/bin/env bash
# The world and the agents as separate processes (lockstep, over DDS on this
# host) reproduce the single-process simulator's trajectory.csv to 1e-9.
#   lockstep_equivalence.sh SCENARIO.yaml DOMAIN
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/$1"
domain="$2"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/dist" --domain "$domain" \
  >"$WORK/launch.log" 2>&1 || { tail -n 30 "$WORK/launch.log"; fail "distributed run failed"; }
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/dist/trajectory.csv" 1e-9
"$CHECK" json "$WORK/dist/summary.json" fallbacks == 0
"$CHECK" json "$WORK/dist/summary.json" rejected_samples == 0
