#!/usr/bin/env bash
# The world says at once when it cannot write its record (not after every
# agent has joined), and a SIGTERM while it waits for agents ends it within
# a second, not at the join timeout.
#   world_start.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
# a record directory that cannot be made (below a regular file)
touch "$WORK/not_a_dir"
t0=$(date +%s%N)
set +e
"$WORLD" --scenario "$scenario" --out "$WORK/not_a_dir/out" --domain "$domain" \
  --join-timeout 30 >"$WORK/unwritable.log" 2>&1
rc=$?
set -e
t1=$(date +%s%N)
[ "$rc" -ne 0 ] || fail "the world ran with an unwritable --out"
grep -q "cannot write the record directory '$WORK/not_a_dir/out'" "$WORK/unwritable.log" ||
  { cat "$WORK/unwritable.log"; fail "the message does not name the directory"; }
ms=$(((t1 - t0) / 1000000))
[ "$ms" -lt 10000 ] || fail "the unwritable --out took $ms ms to be reported"
echo "unwritable --out: refused in $ms ms, exit $rc"
# SIGTERM while waiting for agents (none will come)
"$WORLD" --scenario "$scenario" --out "$WORK/wait" --domain "$domain" --join-timeout 60 \
  >"$WORK/wait.log" 2>&1 &
world=$!
for _ in $(seq 100); do
  grep -q "waiting up to" "$WORK/wait.log" 2>/dev/null && break
  sleep 0.1
done
sleep 0.5
t0=$(date +%s%N)
kill -TERM "$world"
set +e
wait "$world"
set -e
t1=$(date +%s%N)
ms=$(((t1 - t0) / 1000000))
[ "$ms" -lt 1000 ] || fail "SIGTERM took $ms ms to end the waiting world (limit 1000)"
echo "SIGTERM while waiting: the world ended in $ms ms"
