#!/usr/bin/env bash
# Authenticated but not permitted: the permissions confine each identity to
# its own vehicle's partition. Two probes with certificates from the CA join
# before the world and stay through a secure E1 run: "car1" (car 1's own
# identity) and "intruder_signed" (read-only permissions). Both try to
# publish vehicle 2's announcement, control and opinion (partition
# og_vehicle2), and vehicle 2's subgame solutions; a third, "ext2" (an
# external agent's identity for vehicle 2, --external-identity), tries to
# publish subgame solutions in vehicle 2's own partition, which only GiNOD
# agents' identities may. They authenticate and read the world's state (so the
# refusal is the permissions', not a failed handshake), but none of their
# writers is created (the local permissions refuse it) or, were one
# created, matched by anybody; the world rejects nothing and reproduces
# og_sim's trajectory.
#   secure_partition.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
sec="$WORK/sec"
make_material "$sec" --vehicles 2 --extra-identity intruder_signed --external-identity ext2:2
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet

# shellcheck disable=SC2054  # the commas are og_dds_probe's list
forge=(--subscribe-state --forge announce,control,opinion,solution --vehicle 2 --scenario "$scenario")
attempt() {
  local out="$WORK/secure$1" rc=0 p w
  start_probe car1 --domain "$domain" --secure "$sec" --identity car1 --agent-id car1-probe "${forge[@]}"
  start_probe intruder --domain "$domain" --secure "$sec" --identity intruder_signed "${forge[@]}"
  start_probe ext2 --domain "$domain" --secure "$sec" --identity ext2 --subscribe-state \
    --forge solution --vehicle 2 --scenario "$scenario"
  wait_probe_up car1
  wait_probe_up intruder
  wait_probe_up ext2
  run_e1 "$out" direct --domain "$domain" --secure "$sec" || rc=$?
  sleep 1
  stop_probe car1
  stop_probe intruder
  stop_probe ext2
  # whatever became of the run: no writer in vehicle 2's partition matched
  declare -A topics=([car1]="announce control opinion solution"
                     [intruder]="announce control opinion solution" [ext2]="solution")
  for p in car1 intruder ext2; do
    probe_check $p participant == '"created"'
    for w in ${topics[$p]}; do
      probe_check $p writers.$w.matched_max == 0
      if "$CHECK" json "$WORK/$p.json" writers.$w.created == false >/dev/null 2>&1; then
        echo "probe $p: its og/$w writer in og_vehicle2 was refused at creation"
      else
        probe_check $p writers.$w.written ">" 0
        echo "probe $p: its og/$w writer in og_vehicle2 was created but never matched"
      fi
    done
    probe_check $p matched_readers_max == 0
  done
  [ $rc -eq 0 ] || return $rc
  for p in car1 intruder ext2; do
    probe_check $p authenticated ">=" 1  # a member of the system...
    if ! "$CHECK" json "$WORK/$p.json" state.samples ">" 0; then
      # ...that may read the world's state, unless its own matching stalled
      echo "STALL: probe $p authenticated but never matched the world's state writer"
      stalls=$((stalls + 1))
      return $STALL
    fi
  done
  grep -q "og_vehicle2 partition not found in rule" "$WORK/car1.log" &&
    echo "car1: Fast DDS access control: og_vehicle2 partition not found in rule"
  ! grep -rl "car1-probe\|forged" "$out" || fail "a forged sample shows in the run's logs"
  chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
  chk json "$out/summary.json" rejected_samples == 0
  chk json "$out/summary.json" fallbacks == 0
}
with_retries attempt
echo "vehicle 2's partition: car1 and intruder_signed could not publish there, nor ext2 solutions"
