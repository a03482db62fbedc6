#!/usr/bin/env bash
# A vehicle's legitimate owner that sends only invalid opinions (NaN, Inf,
# 1e308, one entry too many: og_bad_owner) costs its sender, not the honest
# car: each counts as car 2's opinion missing for its step, at once. Lockstep
# E1 with car 1's GiNOD agent at the default opinion timeout (10 s): car 1
# never waits it out, never falls back, the episode takes about as long as
# the same episode with an external car 2 that publishes no opinion, and the
# summary names the offender and its count.
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/e1_homogeneous.yaml"
domain="$1"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT

# run NAME CAR2-COMMAND...: a lockstep E1 with car 1's GiNOD agent and car 2
# driven by the command; sets SECONDS_TAKEN
run() {
  local name="$1"
  shift
  local t0 world
  t0=$(date +%s.%N)
  "$WORLD" --scenario "$scenario" --out "$WORK/$name" --domain "$domain" \
    >"$WORK/$name-world.log" 2>&1 &
  world=$!
  pids+=($world)
  "$AGENT" --scenario "$scenario" --vehicle 1 --domain "$domain" >"$WORK/$name-car1.log" 2>&1 &
  pids+=($!)
  "$@" --domain "$domain" >"$WORK/$name-car2.log" 2>&1 &
  pids+=($!)
  wait_world "$world" "$WORK/$name-world.log"
  SECONDS_TAKEN=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
  "$CHECK" csv-rows "$WORK/$name/trajectory.csv" 130
}

run clean "$EXTERNAL" --vehicle 2 --booth-y 0.0
clean=$SECONDS_TAKEN
run bad "$BIN/tests/integration/og_bad_owner" --scenario "$scenario" --vehicle 2 --booth-y 0.0 \
  --report "$WORK/bad_owner.json"
bad=$SECONDS_TAKEN
echo "bad_owner: clean run $clean s, with the bad owner $bad s"

sum="$WORK/bad/summary.json"
"$CHECK" json "$sum" fallbacks == 0
"$CHECK" json "$sum" collision == false
# every step's opinion of car 2 (130, and step 0's) was invalid and counted
"$CHECK" json "$sum" vehicles.1.invalid_opinions '>=' 130
"$CHECK" json "$sum" invalid_opinions '>=' 130
grep -q '"invalid_opinion_agent": "car2-bad-owner"' "$sum" ||
  fail "summary.json does not name car 2's agent as the sender of the invalid opinions"
"$CHECK" json "$sum" vehicles.0.invalid_opinions == 0
grep -q "its agent 'car2-bad-owner' sent [0-9]* invalid opinion" "$WORK/bad-world.log" ||
  fail "the world's log does not name the offender"
if grep -q "did not arrive in time" "$WORK/bad-car1.log"; then
  grep "did not arrive in time" "$WORK/bad-car1.log" | head -n 3
  fail "car 1 waited out the opinion timeout for car 2's invalid opinions"
fi
grep -q "counted as missing" "$WORK/bad-car1.log" ||
  fail "car 1's log does not say it counted car 2's invalid opinions as missing"
# about the clean run's time: a single 10 s opinion timeout would exceed this
awk -v c="$clean" -v b="$bad" 'BEGIN { exit !(b <= 2 * c + 5) }' ||
  fail "the episode with the bad owner took $bad s, the clean one $clean s"
echo "bad_owner: OK"
