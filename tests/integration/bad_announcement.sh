#!/usr/bin/env bash
# Announcements whose own fields are not well formed take no vehicle, free as
# it is: a test publisher announces vehicle 2 of a waiting E1 world with an
# unknown kind (99) and policy (77), an unknown policy, an empty agent_id
# and one with a line break, each otherwise valid (the other string fields'
# checks: tests/unit/messages_test.cpp). The world refuses each, naming the field and value
# (escaped), and at its join timeout still misses vehicle 2.
#   bad_announcement.sh DOMAIN
source "$(dirname "$0")/lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
set +e
"$WORLD" --scenario "$scenario" --out "$WORK/run" --domain "$domain" --join-timeout 12 \
  --world-id "$(printf 'w%.0s' $(seq 64))" >"$WORK/world.log" 2>&1 &
world=$!
set -e
"$BIN/tests/integration/og_inject" --scenario "$scenario" --domain "$domain" \
  --bad-announcements 2 --report "$WORK/inject.json"
"$CHECK" json "$WORK/inject.json" sent == 4
set +e
wait "$world"
rc=$?
set -e
log="$WORK/world.log"
[ $rc -eq 3 ] || { cat "$log"; fail "the world exited with $rc, not 3 (join timeout)"; }
! grep -q "\[info\] vehicle [0-9]*: agent .* joined" "$log" || { cat "$log"; fail "a badly announced agent took a vehicle"; }
grep -q "no agent for vehicle(s) 1, 2" "$log" || { cat "$log"; fail "the world did not miss vehicle 2"; }
for what in "'intruder-kind' in vehicle 2's partition: kind 99 is not a known AgentKind" \
  "'intruder-policy' in vehicle 2's partition: policy 77 is not a known PolicyKind" \
  "agent_id is empty" "agent_id 'intruder\\\\x0avehicle 1: agent \\\\x27x\\\\x27 joined' holds"; do
  grep -q "rejected: announcement .*$what" "$log" || { cat "$log"; fail "no rejection naming '$what'"; }
done
# a 64-character --world-id is the world's own, not a rival's (it ran to its timeout)
! grep -q "another world" "$log" || fail "the world saw its own 64-character id as another's"
echo "bad announcements: all 4 refused, naming the field; vehicle 2 stayed free"
