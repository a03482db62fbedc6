#!/usr/bin/env bash
# A flood from another process on this host costs the honest processes no
# deadline: E1 in real time, the time scale what this machine needs now
# with the same flood running (calibrate_scale in lib.sh: a lockstep run
# first), while from before the start to the end
#   plain:  one probe floods car 2's partition with opinions for step k + 1000
#           signed as car 2's agent, another with controls under a new made-up
#           agent id each (og_dds_probe --burst 25: up to 25 000 samples a
#           second each, as fast as this machine lets them). The world and car 1
#           take every sample as it arrives and keep car 2's agent's apart
#           (dds/drain.hpp); before, the flood pushed car 2's opinions out of
#           car 1's reader while it waited for the state, and the lockstep
#           calibration run waited out 10 s for many a step.
#   secure: the run under DDS Security; the flooders have no security
#           material (no permission at all): the probes forge as above, and
#           og_garbage writes malformed samples of every topic in both
#           partitions and sprays raw RTPS datagrams at every port of the
#           domain (og_garbage --spray).
#           None of it may reach the world or an agent: no sample rejected,
#           none ignored, none of their writers matched.
# Every step once, no fallback, no deadline miss (but for a stall of the
# machine: check_realtime in lib.sh).
#   flood_realtime.sh DOMAIN [plain|secure]
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
mode="${2:-plain}"
scenario="$SCEN/e1_homogeneous.yaml"
sec=()
if [ "$mode" = secure ]; then
  make_material "$WORK/sec" --vehicles 2
  sec=(--secure "$WORK/sec")
fi
# the flooders: at most 900 s, stopped below
BURST="${FLOOD_BURST:-25}"
flood=(--domain "$domain" --vehicle 2 --scenario "$scenario" --period-ms 1 --burst "$BURST"
  --seconds 900)
"$PROBE" "${flood[@]}" --subscribe-state --impersonate --forge opinion --step-ahead 1000 \
  --report "$WORK/ahead.json" >"$WORK/ahead.log" 2>&1 &
ahead=$!
"$PROBE" "${flood[@]}" --subscribe-state --vary-id --forge control \
  --report "$WORK/made_up.json" >"$WORK/made_up.log" 2>&1 &
made_up=$!
# secure: also malformed samples of every topic, and raw RTPS datagrams at
# every port of the domain
garbage=""
if [ "$mode" = secure ]; then
  "$BIN/tests/integration/og_garbage" --domain "$domain" --vehicle 1 2 --period-ms 1 \
    --seconds 900 --spray 1 --report "$WORK/garbage.json" >"$WORK/garbage.log" 2>&1 &
  garbage=$!
fi
started+=($ahead $made_up $garbage)
probe_pid[ahead]=$ahead
probe_pid[made_up]=$made_up
wait_probe_up ahead
wait_probe_up made_up
sleep 1  # discovered (and, in plain mode, matched) before the runs start
# (a lockstep E1 takes seconds; one that waits out opinions a flood pushed
# out takes up to 10 s a step)
CALIBRATION_TIMEOUT=120
calibrate_scale "$scenario" "$domain" "${sec[@]}"
out="$WORK/rt"
timeout -k 5 400 "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$out" \
  --domain "$domain" --clock realtime --time-scale "$SCALE" "${sec[@]}" >"$WORK/launch.log" 2>&1 ||
  { tail -n 30 "$WORK/launch.log"; fail "the real-time episode under the flood failed"; }
stop_probe ahead
stop_probe made_up
if [ -n "$garbage" ]; then
  kill -TERM $garbage 2>/dev/null || true
  wait $garbage || fail "og_garbage failed"
  cat "$WORK/garbage.json"
fi
"$CHECK" csv-rows "$out/trajectory.csv" 130
chk json "$out/summary.json" partial == false
chk json "$out/summary.json" collision == false
check_realtime "$out/summary.json"
probe_check made_up writers.control.written ">" 10000
if [ "$mode" = secure ]; then
  # nothing of theirs got in
  probe_check ahead matched_readers_max == 0
  probe_check made_up matched_readers_max == 0
  # (its og/state writer matches the probes' readers: they are as plain as it)
  for t in og/opinion og/announce og/control og/solution; do
    chk json "$WORK/garbage.json" "$t.matched_max" == 0
  done
  chk json "$WORK/garbage.json" spray.sent ">" 10000
  chk json "$out/summary.json" rejected_samples == 0
  for k in 1 2; do
    grep -q "finished: episode complete (0 samples ignored)" "$out/logs/car$k.log" ||
      fail "car $k's agent ignored samples: something of the flood reached it"
  done
else
  probe_check ahead writers.opinion.matched_max ">=" 1
  probe_check made_up writers.control.matched_max ">=" 1
  chk json "$out/summary.json" rejected_samples ">" 1000  # the flood did reach the world
fi
echo "$mode: a flood from another process cost no deadline (time scale $SCALE)"
