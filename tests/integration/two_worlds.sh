#!/usr/bin/env bash
# Two worlds started at once on one DDS domain, and E1's agents with them.
# Exactly one world leaves at once (exit 2, saying which world runs there),
# the other runs the episode, and the agents follow it whichever they saw
# first: its record equals og_sim's. Before, the agents followed the first
# world they saw and the other waited for its join timeout.
#   two_worlds.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
pids=()
trap 'rc=$?; for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
      [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
for w in a b; do
  "$WORLD" --scenario "$scenario" --out "$WORK/$w" --domain "$domain" --world-id "world-$w" \
    --join-timeout 60 >"$WORK/world_$w.log" 2>&1 &
  pids+=($!)
  eval "pid_$w=$!"
done
for k in 1 2; do
  "$AGENT" --scenario "$scenario" --vehicle $k --domain "$domain" >"$WORK/car$k.log" 2>&1 &
  pids+=($!)
done
timeout -k 5 90 tail --pid "$pid_a" -f /dev/null
timeout -k 5 90 tail --pid "$pid_b" -f /dev/null
set +e
wait "$pid_a"
rc_a=$?
wait "$pid_b"
rc_b=$?
set -e
echo "world-a exit $rc_a, world-b exit $rc_b"
if [ "$rc_a" -eq 0 ] && [ "$rc_b" -eq 2 ]; then stayed=a left=b
elif [ "$rc_a" -eq 2 ] && [ "$rc_b" -eq 0 ]; then stayed=b left=a
else
  tail -n 5 "$WORK/world_a.log" "$WORK/world_b.log"
  fail "expected one world to run the episode (exit 0) and the other to leave (exit 2)"
fi
grep -q "another world, 'world-$stayed', runs on DDS domain $domain" "$WORK/world_$left.log" ||
  fail "world-$left did not say which world runs on the domain"
chk() { "$CHECK" "$@" || fail "og_check $* does not hold"; }
chk csv-equal "$WORK/sim/trajectory.csv" "$WORK/$stayed/trajectory.csv" 1e-9
chk json "$WORK/$stayed/summary.json" fallbacks == 0
[ ! -f "$WORK/$left/trajectory.csv" ] || fail "world-$left recorded an episode"
echo "world-$left left the domain to world-$stayed, which ran E1 as og_sim does"
