#!/usr/bin/env bash
# Every kind of bad input, injected by a test publisher into a lockstep E1
# run, is rejected and counted, and the trajectory is og_sim's.
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/e1_homogeneous.yaml"
domain="$1"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
# slow the lockstep run down a little so the injection lands mid-episode
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/run" --domain "$domain" \
  >"$WORK/launch.log" 2>&1 &
launch=$!
"$BIN/tests/integration/og_inject" --scenario "$scenario" --domain "$domain" --at-step 20 \
  --report "$WORK/inject.json"
wait "$launch" || { tail -n 30 "$WORK/launch.log"; fail "the episode failed"; }
sent=$(grep -o '"sent": [0-9]*' "$WORK/inject.json" | grep -o '[0-9]*$')
refused=$(grep -o '"refused_by_writer": [0-9]*' "$WORK/inject.json" | grep -o '[0-9]*$')
# 12 kinds; Fast DDS 2.9's typed writer does not enforce the IDL bound of 16
# opinion entries, so the over-long one normally goes out and the world
# must refuse it by its size
[ $((sent + refused)) -eq 12 ] || fail "expected 12 bad samples, got $sent sent + $refused refused"
"$CHECK" json "$WORK/run/summary.json" rejected_samples == "$sent"
"$CHECK" json "$WORK/run/summary.json" fallbacks == 0
"$CHECK" csv-equal "$WORK/sim/trajectory.csv" "$WORK/run/trajectory.csv" 1e-9
# each kind is named in the world's log. The injector signs its controls and
# opinions with the owner's agent_id from its own participant: the world
# refuses them for that (identity comes from the writer), before their
# content (NaN, box, step, episode, size: tests/unit/referee_test.cpp)
log="$WORK/run/logs/world.log"
for what in "control signed .* from a participant that did not announce it" \
            "opinion signed .* from a participant that did not announce it" \
            "unknown agent id" "already drives" "not the same scenario"; do
  grep -q "rejected: .*$what" "$log" || fail "no rejection message containing '$what'"
done
owner_signed=$(grep -c "from a participant that did not announce it" "$log")
[ "$owner_signed" -eq $((sent - 3)) ] ||
  fail "$owner_signed owner-signed samples refused by identity, expected $((sent - 3))"
echo "bad input: $sent samples rejected and counted, trajectory unchanged"
