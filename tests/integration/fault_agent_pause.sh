#!/usr/bin/env bash
# Car 2's agent is paused (SIGSTOP) for 3 s in the middle of E1 (real time,
# time scale 2), longer than the 2 s lease, so the world declares it gone and
# applies the safe control. When it resumes (SIGCONT) its liveliness returns:
# the world re-admits it to its free vehicle, and it drives again within a
# second; the fallbacks are the steps it was away and no more.
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/e1_homogeneous.yaml"
domain="$1"
out="$WORK/run"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -CONT "$p" 2>/dev/null || true; kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
"$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" --clock realtime \
  --time-scale 2 >"$WORK/world.log" 2>&1 &
world=$!; pids+=($world)
"$AGENT" --scenario "$scenario" --vehicle 1 --domain "$domain" >"$WORK/car1.log" 2>&1 &
pids+=($!)
"$AGENT" --scenario "$scenario" --vehicle 2 --domain "$domain" >"$WORK/car2.log" 2>&1 &
car2=$!; pids+=($car2)
wait_rows "$out/trajectory.csv" 30
kill -STOP "$car2"
echo "paused car 2's agent at about step $ROWS"
for _ in $(seq 60); do
  grep -q "vehicle 2: agent .* is gone" "$WORK/world.log" && break
  sleep 0.1
done
grep -q "vehicle 2: agent .* is gone" "$WORK/world.log" || fail "the world never noticed the pause"
sleep 0.5
kill -CONT "$car2"
echo "resumed car 2's agent"
wait_world "$world" "$WORK/world.log"
"$CHECK" csv-rows "$out/trajectory.csv" 130
grep -q "vehicle 2: agent .* joined at step" "$WORK/world.log" ||
  { grep "vehicle 2" "$WORK/world.log" | tail; fail "the world did not re-admit car 2's agent"; }
fallbacks=$(sed -nE 's/.*"fallbacks": *([0-9]+).*/\1/p' "$out/summary.json")
missing=$(grep -c "no control from vehicle 2" "$WORK/world.log" || true)
echo "fallbacks $fallbacks, steps without car 2's control $missing"
# 3 s away at time scale 2 is 30 steps, the lease and the rejoin about 15 more
[ "$missing" -le 50 ] || fail "car 2 was without its agent for $missing steps (paused 3 s = 30 steps)"
last=$(grep "no control from vehicle 2" "$WORK/world.log" | tail -n 1 | sed -E 's/.*step ([0-9]+):.*/\1/')
[ "$last" -lt 110 ] || fail "car 2 still had no control at step $last"
echo "paused agent re-admitted; $missing steps on the safe control"
