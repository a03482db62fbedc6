#!/usr/bin/env bash
# Four cars, two booths (16 four-player subgames), in og_sim.
# four_cars_robust.yaml (the robust model): safe (no collision, no station
# entry, no road departure) and live (every car past the station), each
# column through its own booth: cars 1 and 3 (upper) booth 1, cars 2 and 4
# booth 2. four_cars.yaml (the authors' options): runs end to end, every car
# past the station without a collision or a station entry.
source "$(dirname "$0")/lib.sh"
chk() { "$CHECK" "$@" || fail "og_check $* does not hold"; }
"$SIM" --scenario "$SCEN/four_cars_robust.yaml" --out "$WORK/robust" --quiet
s="$WORK/robust/summary.json"
chk json "$s" collision == false
chk json "$s" obstacle_entered == false
chk json "$s" road_departure == false
chk json "$s" passed_all == true
chk json "$s" vehicles.0.booth == 1
chk json "$s" vehicles.1.booth == 2
chk json "$s" vehicles.2.booth == 1
chk json "$s" vehicles.3.booth == 2
"$SIM" --scenario "$SCEN/four_cars.yaml" --out "$WORK/paper" --quiet
s="$WORK/paper/summary.json"
chk json "$s" collision == false
chk json "$s" obstacle_entered == false
chk json "$s" passed_all == true
chk csv-rows "$WORK/paper/trajectory.csv" 180
