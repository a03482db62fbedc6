#!/usr/bin/env bash
# DDS Security on (PKI-DH, Access-Permissions, AES-GCM-GMAC): the world and the
# agents, each with its own identity from deploy/security/make_security.sh,
# run E1 in lockstep (deploy/launch.sh --secure) and reproduce the
# single-process simulator's trajectory to 1e-9. Also: the material script is
# idempotent, and wrong set-ups fail with a message that says what is wrong.
#   secure_e1.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
scenario="$SCEN/e1_homogeneous.yaml"
sec="$WORK/sec"
make_material "$sec" --vehicles 2

# idempotent: a second run keeps every file as it is
sums() { (cd "$sec" && find . -type f ! -name '*.srl' | sort | xargs sha256sum); }
before=$(sums)
make_material "$sec" --vehicles 2
[ "$before" = "$(sums)" ] || fail "make_security.sh changed the material on a second run"
echo "make_security.sh: a second run changed nothing"

# wrong set-ups: a clear message, no participant
expect_error() {  # WHAT PATTERN COMMAND...
  local what="$1" pat="$2"
  shift 2
  set +e
  timeout 30 "$@" >"$WORK/err.log" 2>&1
  local rc=$?
  set -e
  [ $rc -ne 0 ] || fail "$what: exited 0"
  grep -q -- "$pat" "$WORK/err.log" || { cat "$WORK/err.log"; fail "$what: no message matching '$pat'"; }
  echo "$what: refused ($(grep -m1 -- "$pat" "$WORK/err.log" | sed 's/^.*\] //'))"
}
expect_error "unknown identity" "DDS Security file missing: $sec/nobody/cert.pem" \
  "$WORLD" --scenario "$scenario" --out "$WORK/x" --domain "$domain" --secure "$sec" \
  --identity nobody --join-timeout 1
rm "$sec/car2/permissions.p7s"
expect_error "missing permissions" "DDS Security file missing: $sec/car2/permissions.p7s" \
  "$AGENT" --scenario "$scenario" --vehicle 2 --domain "$domain" --secure "$sec"
make_material "$sec" --vehicles 2  # puts it back
expect_error "security with a discovery server" "cannot be combined with a discovery server" \
  "$WORLD" --scenario "$scenario" --out "$WORK/x" --domain "$domain" --secure "$sec" \
  --discovery-server 127.0.0.1:11811 --join-timeout 1
expect_error "launch --secure --external" "does not support DDS Security" \
  "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$WORK/x" --domain "$domain" \
  --secure "$sec" --external 2:0.0

"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
attempt() {
  local out="$WORK/secure$1"
  run_e1 "$out" launch --domain "$domain" --secure "$sec" || return $?
  grep -q "DDS Security from $sec" "$out.log" || fail "launch.sh did not run with security"
  chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
  chk json "$out/summary.json" fallbacks == 0
  chk json "$out/summary.json" rejected_samples == 0
  chk json "$out/summary.json" step_overhead_ms_median ">=" 0
  # the two GiNOD agents shared the subgames over the secure topics
  for k in 1 2; do
    grep -q "shared solving: solved [1-9][0-9]* subgames of my shares, received [1-9]" \
      "$out/logs/car$k.log" || fail "car $k's agent did not share the subgames under security"
  done
}
with_retries attempt
echo "secure E1: reproduced og_sim's trajectory"
