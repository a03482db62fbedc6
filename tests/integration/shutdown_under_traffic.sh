#!/usr/bin/env bash
# SIGTERM with samples in flight: the world (under valgrind's memcheck where
# installed: any read of freed memory, e.g. a DDS listener called after its
# owner died, fails the run) and both E1 agents are stopped in the middle of
# the episode while og_garbage floods every topic of vehicle 1's partition
# and og_state, and a probe floods controls and opinions signed as car 2.
# Every process must stop by itself, promptly, with its "stopped" status
# (world 4, agents 130), no crash, no memcheck error, and the record cut at
# a whole row.
#   shutdown_under_traffic.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
out="$WORK/run"
vg=()
if command -v valgrind >/dev/null; then
  vg=(valgrind -q --error-exitcode=99 --leak-check=no)
else
  echo "valgrind not installed: the world runs without memcheck (exit statuses still checked)"
fi
"$BIN/tests/integration/og_garbage" --domain "$domain" --vehicle 1 --seconds 120 --period-ms 20 \
  >"$WORK/garbage.log" 2>&1 &
started+=($!)
start_probe twin --domain "$domain" --subscribe-state --impersonate --vehicle 2 \
  --scenario "$scenario" --forge control,opinion --period-ms 20
wait_probe_up twin
for k in 1 2; do
  "$AGENT" --scenario "$scenario" --vehicle $k --domain "$domain" >"$WORK/car$k.log" 2>&1 &
  eval "car$k=$!"
  started+=($!)
done
"${vg[@]}" "$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" --step-timeout 5 \
  >"$WORK/world.log" 2>&1 &
world=$!
started+=($world)
wait_rows "$out/trajectory.csv" 10
t0=$(date +%s.%N)
kill -TERM "$world" "$car1" "$car2"
rcs=()
for p in "$world" "$car1" "$car2"; do
  timeout -k 2 20 tail --pid "$p" -f /dev/null || fail "process $p did not stop within 20 s of SIGTERM"
  set +e
  wait "$p"
  rcs+=($?)
  set -e
done
t1=$(date +%s.%N)
echo "exit statuses: world ${rcs[0]}, car 1 ${rcs[1]}, car 2 ${rcs[2]}; all stopped in $(echo "$t1 - $t0" | bc) s"
! grep -l "terminate called\|Segmentation\|Invalid read\|Invalid write\|AddressSanitizer" \
  "$WORK"/world.log "$WORK"/car*.log || fail "a process crashed or touched freed memory"
[ "${rcs[0]}" -ne 99 ] || { grep -B2 -A20 "Invalid" "$WORK/world.log" | head -40; fail "memcheck found an error in the world"; }
[ "${rcs[0]}" -eq 4 ] || { tail -n 5 "$WORK/world.log"; fail "the world exited with ${rcs[0]}, not 4 (stopped)"; }
[ "${rcs[1]}" -eq 130 ] && [ "${rcs[2]}" -eq 130 ] || fail "an agent exited with ${rcs[1]}/${rcs[2]}, not 130"
grep -q "episode aborted: stopped by signal" "$WORK/world.log" || fail "the world did not say it was stopped"
fields=$(head -n 1 "$out/trajectory.csv" | tr ',' '\n' | wc -l)
awk -F, -v n="$fields" 'NF != n { exit 1 }' "$out/trajectory.csv" || fail "a cut-off row in trajectory.csv"
"$CHECK" json "$out/summary.json" partial == true
stop_probe twin
echo "stopped under traffic: clean exits, no memory errors"
