#!/usr/bin/env bash
# Identity comes from the DDS writer, not from the payload: another
# participant on this host that signs with vehicle 2's agent id (it is in
# every world state) changes nothing. Two probes join before the world and
# stay through a lockstep E1 run, plain (no DDS Security):
#   "twin" publishes in og_vehicle2, as vehicle 2's agent: an announcement
#     (a kick: the id is live), car 2's opinion z = (50, -50) for every
#     step, and a solution of every subgame for every step (of the right
#     sizes, with a plan that parks every car at (50, 50)); it leaves the
#     domain at step 60, so that the agents would take car 2's agent for
#     gone had they taken its announcement;
#   "crossed" publishes car 2's opinion and subgame solutions, signed
#     likewise, in og_vehicle1 (what car 1's own identity could do under
#     DDS Security).
#   og_garbage writes malformed samples (a bool byte of 2, a sequence past
#     its bound, a cut-off sample) on every topic, as vehicle 2 and as a world.
# Car 1's agent must ignore all of them (its log says why), model nobody as gone,
# and the run must reproduce og_sim's trajectory; the world rejects them too.
#   forged_identity.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet

common=(--domain "$domain" --subscribe-state --impersonate --vehicle 2 --scenario "$scenario"
  --opinion-z 50 -50 --period-ms 2)
start_probe twin "${common[@]}" --forge announce,opinion,solution --until-step 60
start_probe crossed "${common[@]}" --forge opinion,solution --partition-of 1
wait_probe_up twin
wait_probe_up crossed
# (the opinions it always wrote: one in three is too long for a reader,
# and Fast DDS logs each such, more than its log limit lets through;
# malformed_opinions.sh has every kind)
"$BIN/tests/integration/og_garbage" --domain "$domain" --vehicle 2 --seconds 240 \
  --opinion-kinds bad_bool,long_seq,cut --report "$WORK/garbage.json" >"$WORK/garbage.log" 2>&1 &
garbage=$!
started+=($garbage)
out="$WORK/run"
timeout -k 5 240 "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$out" \
  --domain "$domain" >"$WORK/launch.log" 2>&1 || { tail -n 30 "$WORK/launch.log"; fail "the run failed"; }
stop_probe twin
stop_probe crossed
kill -TERM $garbage 2>/dev/null || true
wait $garbage || fail "og_garbage failed"
cat "$WORK/garbage.json"
for t in og/opinion og/announce og/control og/state og/solution; do
  chk json "$WORK/garbage.json" "$t.written" ">" 100
  chk json "$WORK/garbage.json" "$t.matched_max" ">=" 1  # it reached somebody
done
probe_check twin writers.opinion.written ">" 100
probe_check twin writers.opinion.matched_max ">=" 1   # its samples did reach the others
probe_check crossed writers.opinion.written ">" 100
probe_check crossed writers.opinion.matched_max ">=" 1
for p in twin crossed; do
  probe_check $p writers.solution.written ">" 100
  probe_check $p writers.solution.matched_max ">=" 1
done
grep -q "og_garbage: ready" "$WORK/garbage.log" || fail "og_garbage did not start"
log1="$out/logs/car1.log"
grep -q "ignored: an opinion for vehicle 2 not from its agent" "$log1" ||
  fail "car 1's agent did not say it ignored the twin's opinions"
grep -q "ignored: an opinion for vehicle 2 in vehicle 1's partition" "$log1" ||
  fail "car 1's agent did not say it ignored the crossed opinions"
grep -q "ignored: a subgame solution in vehicle 2's partition not from its agent" "$log1" ||
  fail "car 1's agent did not say it ignored the twin's subgame solutions"
# (car 1 reads no solutions in its own partition: car 2's agent does)
grep -q "ignored: a subgame solution for vehicle 2 in vehicle 1's partition" "$out/logs/car2.log" ||
  fail "car 2's agent did not say it ignored the crossed subgame solutions"
grep -q "shared solving: solved [1-9][0-9]* subgames of my shares, received [1-9]" "$log1" ||
  fail "car 1's agent did not share the subgames with car 2's"
grep -q "announced by a participant other than the one the world registered" "$log1" ||
  fail "car 1's agent did not refuse the twin's announcement"
! grep -q "is gone" "$log1" || fail "car 1's agent took car 2's agent for gone"
# Fast DDS's own error line per oversize sample is rate-limited too
grep -q "\[Fast DDS\] [0-9]* more log lines in the last second, not shown" "$out/logs/world.log" ||
  fail "Fast DDS's log lines about the malformed samples were not rate-limited"
chk json "$out/summary.json" rejected_samples ">" 0
chk json "$out/summary.json" fallbacks == 0
chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
echo "forged samples signed as vehicle 2's agent: ignored by the agents and the world"
