#!/usr/bin/env bash
# Malformed opinions in flight change nothing: og_garbage, another plain
# participant on this host, publishes opinions that do not deserialise (an
# agent id claiming 4 GB, a z claiming 2^31-1 or 2^32-1 entries, no bytes at
# all, a bool of 2, a z past its bound, a cut-off sample) and well-formed
# ones about vehicles the scenario does not have, in both vehicles'
# partitions, from before the world starts to after it ends. Each of four
# lockstep E1 episodes must start, complete without a fallback and reproduce
# og_sim's trajectory to 1e-9. (Fast DDS files a sample under the key of whatever its
# reader's scratch object holds after deserialising, failed or not: such
# samples took instances of their own until the real vehicle's opinion was
# refused and the world never started, or landed in the real vehicle's
# instance and pushed its opinions out; common/dds/participant.cpp, KeyRule.)
#   malformed_opinions.sh DOMAIN [KINDS]   (og_garbage --opinion-kinds; default all)
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
kinds="${2:-bad_bool,long_seq,cut,str_huge,seq_huge,empty,far_key}"
scenario="$SCEN/e1_homogeneous.yaml"
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
# 8 samples every ms per partition: up to 8000 a second in each
"$BIN/tests/integration/og_garbage" --domain "$domain" --vehicle 1 2 --topics opinion \
  --opinion-kinds "$kinds" --period-ms 1 --burst 8 --seconds 240 --report "$WORK/garbage.json" \
  >"$WORK/garbage.log" 2>&1 &
garbage=$!
started+=($garbage)
# wait_garbage PATTERN: until og_garbage's log holds PATTERN (at most 20 s)
wait_garbage() {
  for _ in $(seq 200); do
    grep -q "$1" "$WORK/garbage.log" && return 0
    kill -0 $garbage 2>/dev/null || { cat "$WORK/garbage.log"; fail "og_garbage exited early"; }
    sleep 0.1
  done
  tail -n 20 "$WORK/garbage.log"
  fail "og_garbage: no '$1' after 20 s"
}
wait_garbage "og_garbage: ready"
# The world first, and the agents once the world's readers of both
# partitions get the malformed opinions. The world runs four lockstep
# episodes back to back (about a second each), the agents following it: on a
# busy machine an agent's readers may match og_garbage only during the first
# ones, and one episode could be over before they did. Every episode must
# start, complete and equal og_sim's, and at some point all three readers of
# each partition must have had the malformed opinions at once.
out="$WORK/run"
episodes=4
timeout -k 5 200 "$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" \
  --episodes $episodes --join-timeout 60 >"$WORK/world.log" 2>&1 &
world=$!
started+=($world)
for k in 1 2; do wait_garbage "og/opinion in og_vehicle$k: 1 readers"; done
for k in 1 2; do
  timeout -k 5 200 "$AGENT" --scenario "$scenario" --vehicle $k --domain "$domain" --stay \
    >"$WORK/car$k.log" 2>&1 &
  eval "car$k=\$!"
  started+=($!)
done
set +e
wait $world
rc=$?
set -e
# (--stay: the agents wait for a next episode until told to stop, and then
# exit with 130)
for k in 1 2; do
  eval "p=\$car$k"
  kill -TERM "$p" 2>/dev/null || true
  set +e
  wait "$p"
  arc=$?
  set -e
  [ $arc -eq 130 ] || { tail -n 20 "$WORK/car$k.log"; fail "car $k's agent failed ($arc)"; }
done
kill -TERM $garbage 2>/dev/null || true
wait $garbage || fail "og_garbage failed"
cat "$WORK/garbage.json"
if [ $rc -ne 0 ]; then
  tail -n 20 "$WORK/world.log"
  fail "the world with malformed opinions in flight failed ($rc)"
fi
chk json "$WORK/garbage.json" og/opinion.written ">" 1000
# each partition's opinions are read by the world and both agents
chk json "$WORK/garbage.json" og/opinion.matched_max ">=" 3
for k in 1 2; do
  grep -q "og/opinion in og_vehicle$k: 3 readers" "$WORK/garbage.log" ||
    fail "not every reader of vehicle $k's opinions got the malformed ones at once"
done
for e in $(seq $episodes); do
  rec="$out/$(printf 'episode-%04d' "$e")"
  chk json "$rec/summary.json" partial == false
  chk json "$rec/summary.json" fallbacks == 0
  chk csv-equal "$WORK/sim/trajectory.csv" "$rec/trajectory.csv" 1e-9
done
echo "malformed opinions ($kinds) in flight: the episode started and equals og_sim's"
