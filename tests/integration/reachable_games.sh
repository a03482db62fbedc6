#!/usr/bin/env bash
# planner.reachable_games (eight_cars_every_booth_robust.yaml: eight cars,
# four booths, every booth an option of every car): with it the episode is
# safe and live, the four booths all take traffic, and it solves fewer group
# games than the same scenario with the option off (every booth in every
# game), which is run here too. Then six seeds of random starts
# (symmetry.start_sigma 1 m) with the option: safe and live in every one.
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/sweep_lib.sh"
scenario="$SCEN/eight_cars_every_booth_robust.yaml"
grep -q '^  reachable_games: true' "$scenario" || fail "$scenario does not set reachable_games"
sed 's/^  reachable_games: true/  reachable_games: false/' "$scenario" >"$WORK/off.yaml"
"$SIM" --scenario "$scenario" --out "$WORK/on" --quiet
"$SIM" --scenario "$WORK/off.yaml" --out "$WORK/off" --quiet
on="$WORK/on/summary.json"
for k in collision road_departure obstacle_entered; do "$CHECK" json "$on" "$k" == false; done
"$CHECK" json "$on" passed_all == true
"$CHECK" json "$on" fallbacks == 0
for b in 1 2 3 4; do
  found=0
  for v in $(seq 0 7); do
    if "$CHECK" json "$on" "vehicles.$v.booth" == "$b" >/dev/null 2>&1; then found=1; fi
  done
  [ "$found" -eq 1 ] || fail "no car took booth $b"
done
games_off=$(sed -n 's/^ *"group_games_solved": \([0-9]*\).*/\1/p' "$WORK/off/summary.json")
[ -n "$games_off" ] || fail "the run without the option reports no group games"
"$CHECK" json "$on" group_games_solved "<" "$games_off"

sed -E 's/^  sigma: (.*)$/  sigma: \1\n  start_sigma: 1.0/' "$scenario" >"$WORK/starts.yaml"
grep -q '^  start_sigma: 1.0$' "$WORK/starts.yaml" || fail "start_sigma not set in the copy"
og_sweep starts "$WORK/starts.yaml" 6 --steps 220  # the last cars need the whole episode
sweep_safe_and_live starts "random starts with reachable_games"
echo "reachable games: every booth used, safe and live, fewer games than $games_off; six random starts safe and live"
