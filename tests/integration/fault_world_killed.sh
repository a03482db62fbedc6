#!/usr/bin/env bash
# The world is killed (SIGKILL) mid-episode: the agents notice, stop, and
# exit non-zero with a clear message within a bounded wait; the record on
# disk is readable and says it is partial; a restarted world starts a new
# episode id.
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/e1_homogeneous.yaml"
domain="$1"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
"$WORLD" --scenario "$scenario" --out "$WORK/a" --domain "$domain" --clock realtime \
  --time-scale 2 >"$WORK/world_a.log" 2>&1 &
world=$!; pids+=($world)
"$AGENT" --scenario "$scenario" --vehicle 1 --domain "$domain" --world-timeout 3 \
  >"$WORK/car1.log" 2>&1 &
car1=$!; pids+=($car1)
"$AGENT" --scenario "$scenario" --vehicle 2 --domain "$domain" --world-timeout 3 \
  >"$WORK/car2.log" 2>&1 &
car2=$!; pids+=($car2)
wait_rows "$WORK/a/trajectory.csv" 30
rows=$ROWS
kill -9 "$world"
killed=$(date +%s.%N)
for car in "$car1" "$car2"; do
  set +e
  timeout 20 tail --pid="$car" -f /dev/null
  wait "$car"
  rc=$?
  set -e
  [ "$rc" -ne 0 ] || fail "an agent exited 0 after the world was killed"
  [ "$rc" -ne 124 ] || fail "an agent did not stop within 20 s"
done
took=$(awk -v a="$(date +%s.%N)" -v b="$killed" 'BEGIN{print a-b}')
grep -q "the world is gone" "$WORK/car1.log" || fail "car 1 did not say why it stopped"
grep -q "the world is gone" "$WORK/car2.log" || fail "car 2 did not say why it stopped"
echo "both agents stopped ${took} s after the world was killed"
# the partial record: every finished step is there, and it says it is partial
lines=$(($(wc -l <"$WORK/a/trajectory.csv") - 1))
[ "$lines" -ge "$rows" ] || fail "the record lost steps ($lines < $rows)"
"$CHECK" json "$WORK/a/summary.json" partial == true
"$CHECK" csv-rows "$WORK/a/trajectory.csv" "$lines"
# a restarted world: a new episode id
"$WORLD" --scenario "$scenario" --out "$WORK/b" --domain "$domain" --join-timeout 1 \
  >"$WORK/world_b.log" 2>&1 || true
ep_a=$(grep -o "episode [0-9]*" "$WORK/world_a.log" | head -n 1)
ep_b=$(grep -o "episode [0-9]*" "$WORK/world_b.log" | head -n 1)
[ -n "$ep_a" ] && [ -n "$ep_b" ] && [ "$ep_a" != "$ep_b" ] ||
  fail "the restarted world's episode ($ep_b) is not new (was $ep_a)"
echo "restarted world: $ep_b (was $ep_a)"
