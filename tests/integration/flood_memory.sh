#!/usr/bin/env bash
# The world's memory stays flat under floods: eight lockstep E1 episodes
# back to back while probes publish, every 2 ms each, opinions for steps far
# ahead (signed as car 2's agent), and opinions and controls under a new
# made-up agent id every sample (which, keyed by vehicle, cannot use up the
# readers' instances). The world's RSS, sampled every 0.05 s, may not grow by more than
# 2 MB from the first episode's second half to the end; every episode
# completes without a fallback, and the rejections are counted. (With the
# readers' 8-sample history, the flood pushed real opinions out and an
# episode took minutes; with controls and opinions keyed by agent id, made-up
# ids used up the instances and car 2's opinions were refused for good.)
#   flood_memory.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
out="$WORK/run"
common=(--domain "$domain" --subscribe-state --vehicle 2 --scenario "$scenario" --period-ms 2)
start_probe ahead "${common[@]}" --impersonate --forge opinion --step-ahead 1000
start_probe made_up "${common[@]}" --vary-id --forge opinion,control
wait_probe_up ahead
wait_probe_up made_up
"$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$out" --domain "$domain" --episodes 8 \
  --pidfile "$WORK/pids" >"$WORK/launch.log" 2>&1 &
launch=$!
started+=($launch)
for _ in $(seq 100); do [ -s "$WORK/pids" ] && break; sleep 0.1; done
world=$(awk '$1 == "world" { print $2 }' "$WORK/pids")
[ -n "$world" ] || fail "launch.sh wrote no world pid"
: >"$WORK/rss"
while kill -0 "$world" 2>/dev/null; do
  awk '/^VmRSS/ { print $2 }' "/proc/$world/status" 2>/dev/null >>"$WORK/rss" || true
  sleep 0.05
done
set +e
wait $launch
rc=$?
set -e
[ $rc -eq 0 ] || { tail -n 20 "$WORK/launch.log"; fail "launch.sh failed ($rc)"; }
stop_probe ahead
stop_probe made_up
probe_check ahead writers.opinion.matched_max ">=" 1
probe_check made_up writers.opinion.written ">" 1000
for e in "$out"/episode-*; do
  chk json "$e/summary.json" partial == false
  chk json "$e/summary.json" rejected_samples ">" 0
  chk json "$e/summary.json" fallbacks == 0   # nor does the flood cost a step
done
n=$(wc -l <"$WORK/rss")
# eight episodes take about 7 s on a quiet machine: some 130 samples
[ "$n" -ge 60 ] || fail "only $n RSS samples"
# KB: the median of the samples in the first episode's second half, and the
# largest of the last tenth
start=$(sed -n "$((n / 16)),$((n / 8))p" "$WORK/rss" | sort -n | awk '{ a[NR] = $1 } END { print a[int((NR + 1) / 2)] }')
end=$(tail -n $((n / 10 + 1)) "$WORK/rss" | sort -n | tail -n 1)
growth=$((end - start))
grep -h "episode .*: waiting\|record:" "$out"/logs/world.log | cut -c1-60
echo "world RSS: $start KB early, $end KB at the end ($n samples): growth $growth KB"
[ "$growth" -le 2048 ] || fail "the world's memory grew by $growth KB under the flood"
