#!/usr/bin/env bash
# og_bridge beside E1 in real time, with a Foxglove client subscribed to
# every channel: every step once, no fallback and no deadline miss beyond a
# stall (check_realtime in lib.sh), no collision, every step on /scene; and
# the bridge's CPU time per step (user + system, from /proc), which it
# prints. Where the bridge is built this is the real-time E1 test (it checks
# what realtime.sh checks, with the bridge watching).
#   bridge_realtime.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/bridge_lib.sh"
domain="$1"
scen="$SCEN/e1_homogeneous.yaml"
calibrate_scale "$scen" "$domain"
start_bridge bridge --scenario "$scen" --domain "$domain"
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/c.json" --timeout 400 &
client=$!
wait_clients "$WORK/bridge.log" 1
cpu0=$(awk '{ print $14 + $15 }' "/proc/$BRIDGE_PID/stat")
run_watched "$scen" "$WORK/rt" "$domain" "$WORK/bridge.log" --clock realtime --time-scale "$SCALE"
wait "$client" || fail "the client failed"
cpu1=$(awk '{ print $14 + $15 }' "/proc/$BRIDGE_PID/stat")
stop_bridge
"$CHECK" csv-rows "$WORK/rt/trajectory.csv" 130
"$CHECK" json "$WORK/rt/summary.json" partial == false
check_realtime "$WORK/rt/summary.json"
"$CHECK" json "$WORK/rt/summary.json" collision == false
node "$BRIDGE_JS/check_poses.js" "$WORK/c.json" "$WORK/rt/trajectory.csv"
hz=$(getconf CLK_TCK)
awk -v a="$cpu0" -v b="$cpu1" -v hz="$hz" 'BEGIN {
  printf "bridge CPU: %.2f s user+system over the episode, %.2f ms per step (130 steps)\n",
    (b - a) / hz, (b - a) / hz * 1000 / 130 }'
