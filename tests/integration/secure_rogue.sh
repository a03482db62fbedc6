#!/usr/bin/env bash
# Participants without a certificate from the CA get nothing in and nothing
# out. Two probes join the domain before the world and stay through a secure
# E1 run: "rogue1", with a complete set of material from another CA (same CA
# name, another key: it may do anything by its own documents), and one with
# no security at all. Both subscribe og/state and forge vehicle 2's
# announcement, control and opinion and a world state of their own. Neither
# may receive a world state or match any endpoint of the run; the world
# rejects nothing (nothing reached it) and reproduces og_sim's trajectory.
# A plain run first shows that the probe does see a world that is there.
#   secure_rogue.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
sec="$WORK/sec"
make_material "$sec" --vehicles 2 --rogue rogue1
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet

# control experiment, no security anywhere: the probe sees the world's states
# and its (harmless: refused) announcement for a vehicle the scenario does
# not have, in vehicle 2's partition, matches the agents' readers there
start_probe seeing --domain "$domain" --subscribe-state --forge announce --vehicle 3 \
  --partition-of 2 --scenario "$scenario"
wait_probe_up seeing
timeout -k 5 240 "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/plain" \
  --domain "$domain" >"$WORK/plain.log" 2>&1 || { tail -n 30 "$WORK/plain.log"; fail "plain run failed"; }
stop_probe seeing
probe_check seeing state.samples ">" 0
probe_check seeing writers.announce.matched_max ">=" 1

# the secure run with the two outsiders present from before the start
# shellcheck disable=SC2054  # the commas are og_dds_probe's list
forge=(--subscribe-state --forge announce,control,opinion,state --vehicle 2 --scenario "$scenario")
attempt() {
  local out="$WORK/secure$1" rc=0 p
  start_probe rogue --domain "$domain" --secure "$sec/rogue" --identity rogue1 "${forge[@]}"
  start_probe nosec --domain "$domain" "${forge[@]}"
  wait_probe_up rogue
  wait_probe_up nosec
  sleep 1  # discovery (and the failing handshakes) under way before the world starts
  run_e1 "$out" direct --domain "$domain" --secure "$sec" || rc=$?
  sleep 1
  stop_probe rogue
  stop_probe nosec
  # whatever became of the run: nothing went in or out
  for p in rogue nosec; do
    probe_check $p participant == '"created"'
    probe_check $p writers.control.written ">" 0   # it did try
    probe_check $p state.samples == 0              # no world state came in
    probe_check $p state.matched_max == 0
    probe_check $p matched_readers_max == 0        # no forged sample went out
    probe_check $p authenticated == 0
  done
  [ $rc -eq 0 ] || return $rc
  # the rogue's handshakes were tried and failed (the others' are not trusted)
  probe_check rogue unauthenticated ">" 0
  ! grep -rl "forged" "$out" || fail "a forged sample shows in the run's logs"
  chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
  chk json "$out/summary.json" rejected_samples == 0
  chk json "$out/summary.json" fallbacks == 0
}
with_retries attempt
echo "rogue and unsecured participants: nothing received, nothing delivered"
