#!/usr/bin/env bash
# Malformed opinions in flight change nothing: og_garbage, another plain
# participant on this host, publishes opinions that do not deserialise (an
# agent id claiming 4 GB, a z claiming 2^31-1 or 2^32-1 entries, no bytes at
# all, a bool of 2, a z past its bound, a cut-off sample) and well-formed
# ones about vehicles the scenario does not have, in both vehicles'
# partitions, from before the world starts to after it ends. The lockstep E1
# run must start, complete without a fallback and reproduce og_sim's
# trajectory to 1e-9. (Fast DDS files a sample under the key of whatever its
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
# the agents first, and the world once both agents' readers of both
# partitions get the malformed opinions: they are in flight from the
# episode's first sample on
for k in 1 2; do
  timeout -k 5 200 "$AGENT" --scenario "$scenario" --vehicle $k --domain "$domain" \
    >"$WORK/car$k.log" 2>&1 &
  eval "car$k=\$!"
  started+=($!)
done
for k in 1 2; do wait_garbage "og/opinion in og_vehicle$k: 2 readers"; done
out="$WORK/run"
set +e
timeout -k 5 200 "$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" \
  --join-timeout 30 >"$WORK/world.log" 2>&1
rc=$?
set -e
for k in 1 2; do
  eval "p=\$car$k"
  wait "$p" || { tail -n 20 "$WORK/car$k.log"; fail "car $k's agent failed"; }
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
    fail "the world's reader of vehicle $k's opinions never got the malformed ones"
done
chk json "$out/summary.json" partial == false
chk json "$out/summary.json" fallbacks == 0
chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
echo "malformed opinions ($kinds) in flight: the episode started and equals og_sim's"
