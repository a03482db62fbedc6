#!/usr/bin/env bash
# Car 1's agent is killed (SIGKILL) in the middle of E1 (real time, time
# scale 2) and restarted 2 s later. The episode completes; the world applied
# the safe control for the steps the agent was away (within one step); the
# restarted agent rejoined within 1 s of starting and resumed from its last
# published opinion, not the neutral one; every step is recorded once.
# (The restart waits until the world has noticed the death, about 2 s: an
# agent restarted sooner waits for the vehicle and takes it over then.)
source "$(dirname "$0")/lib.sh"
scenario="$SCEN/e1_homogeneous.yaml"
domain="$1"
out="$WORK/run"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
epoch() { date -d "$1" +%s.%N; }  # "2026-12-13 04:05:10.884" -> seconds
"$WORLD" --scenario "$scenario" --out "$out" --domain "$domain" --clock realtime \
  --time-scale 2 >"$WORK/world.log" 2>&1 &
world=$!; pids+=($world)
"$AGENT" --scenario "$scenario" --vehicle 1 --domain "$domain" >"$WORK/car1.log" 2>&1 &
car1=$!; pids+=($car1)
"$AGENT" --scenario "$scenario" --vehicle 2 --domain "$domain" >"$WORK/car2.log" 2>&1 &
pids+=($!)
# kill car 1 once 60 steps are on disk
wait_rows "$out/trajectory.csv" 60
rows=$ROWS
kill -9 "$car1"
echo "killed car 1's agent at about step $rows"
for _ in $(seq 100); do
  grep -q "vehicle 1: agent .* is gone" "$WORK/world.log" && break
  sleep 0.1
done
grep -q "vehicle 1: agent .* is gone" "$WORK/world.log" || fail "the world never noticed car 1 died"
sleep 0.5
restart=$(date +"%Y-%m-%d %H:%M:%S.%N")
"$AGENT" --scenario "$scenario" --vehicle 1 --domain "$domain" >"$WORK/car1b.log" 2>&1 &
pids+=($!)
wait_world "$world" "$WORK/world.log"
"$CHECK" csv-rows "$out/trajectory.csv" 130
"$CHECK" json "$out/summary.json" partial == false
"$CHECK" json "$out/summary.json" collision == false

# the steps car 1 was away: the world's warnings about its missing control
missing=$(grep -c "no control from vehicle 1" "$WORK/world.log" || true)
first=$(grep -m1 "no control from vehicle 1" "$WORK/world.log" | sed -E 's/.*step ([0-9]+):.*/\1/')
last=$(grep "no control from vehicle 1" "$WORK/world.log" | tail -n 1 | sed -E 's/.*step ([0-9]+):.*/\1/')
away=$((last - first + 1))
[ "$missing" -eq "$away" ] || fail "car 1 missed $missing steps between steps $first and $last: not one absence"
[ "$first" -ge $((rows - 1)) ] && [ "$first" -le $((rows + 3)) ] ||
  fail "car 1's first missed step $first is not where it was killed (about $rows)"
fallbacks=$(grep -o '"fallbacks": *[0-9]*' "$out/summary.json" | grep -o '[0-9]*$')
diff=$((fallbacks - away)); diff=${diff#-}
[ "$diff" -le 1 ] || fail "fallbacks $fallbacks, but car 1 was away for $away steps"
echo "car 1 away for $away steps (steps $first..$last), fallbacks $fallbacks"

# rejoined within 1 s of starting
joined=$(grep "vehicle 1: agent .* joined .* at step" "$WORK/world.log" | tail -n 1 | cut -c2-24)
[ -n "$joined" ] || fail "the world never saw car 1 rejoin"
delay=$(echo "$(epoch "$joined") - $(epoch "$restart")" | bc -l 2>/dev/null ||
        awk -v a="$(epoch "$joined")" -v b="$(epoch "$restart")" 'BEGIN{print a-b}')
awk -v d="$delay" 'BEGIN{exit !(d < 1.0)}' || fail "car 1 rejoined $delay s after its restart"
echo "car 1 rejoined $delay s after its restart"

# resumed from its last published opinion, not from neutral
line=$(grep "resuming from my last published opinion" "$WORK/car1b.log" || true)
[ -n "$line" ] || fail "the restarted agent did not resume an opinion"
echo "restarted agent: ${line#*] }"
z=$(sed -E 's/.*z = \[([^]]*)\].*/\1/' <<<"$line")
awk -v z="$z" 'BEGIN{n=split(z,a,", "); m=0; for(i=1;i<=n;i++){v=a[i]<0?-a[i]:a[i]; if(v>m)m=v}; exit !(m > 0.5)}' ||
  fail "the resumed opinion [$z] is (near) neutral"
