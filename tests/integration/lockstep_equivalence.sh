#!/usr/bin/env bash
# The world and the agents as separate processes (lockstep, over DDS on this
# host) reproduce the single-process simulator's trajectory.csv to 1e-9:
# with shared subgame solving (the default: the GiNOD agents split every
# step's subgames and use each other's solutions) or, with "alone", every
# agent solving every subgame itself. With "groups" the scenario's games are
# those of interaction groups (solver.max_players): shared solving is asked
# for, and every agent says it solved the games of its own group.
#   lockstep_equivalence.sh SCENARIO.yaml DOMAIN [alone|groups]
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/$1"
domain="$2"
mode="${3:-shared}"
shared=on
[ "$mode" = alone ] && shared=off
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/dist" --domain "$domain" \
  --shared-solving "$shared" >"$WORK/launch.log" 2>&1 ||
  { tail -n 30 "$WORK/launch.log"; fail "distributed run failed"; }
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/dist/trajectory.csv" 1e-9
"$CHECK" json "$WORK/dist/summary.json" fallbacks == 0
"$CHECK" json "$WORK/dist/summary.json" rejected_samples == 0
for log in "$WORK"/dist/logs/car*.log; do
  if [ "$mode" = groups ]; then
    # each L0 agent solved the games of its own group only
    grep -Eq "shared solving: the games are those of interaction groups .*; solved [1-9][0-9]* group games in [0-9]+ steps \(the groups of my vehicle" "$log" ||
      fail "$(basename "$log"): no interaction groups' games of its own reported"
  elif [ "$shared" = on ]; then
    # every agent solved a share and used the others' solutions
    grep -q "shared solving: solved [1-9][0-9]* subgames of my shares, received [1-9]" "$log" ||
      fail "$(basename "$log"): no shared solving reported"
  else
    grep -q "shared solving: off" "$log" || fail "$(basename "$log"): shared solving not off"
  fi
  grep "shared solving" "$log"
done
