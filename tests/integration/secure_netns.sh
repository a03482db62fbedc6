#!/usr/bin/env bash
# Secure E1 across "hosts": the world in one network namespace, each agent in
# its own, joined by veth pairs to a bridge in a fourth (the set-up of
# netns_hosts.sh). No discovery server: Fast DDS 2.9.1 cannot combine it with
# DDS Security, so the participants find each other by multicast (--lan), or
# with MODE "peers" by unicast initial peers (--peers, the three addresses).
# Completes with the single-process simulator's result; everything made here
# is removed.
#   secure_netns.sh DOMAIN [lan|peers]
source "$(dirname "$0")/lib.sh"
[ "$(id -u)" -eq 0 ] || skip "network namespaces need root (running as uid $(id -u))"
command -v ip >/dev/null || skip "iproute2 (ip) is not installed"
source "$(dirname "$0")/secure_lib.sh"
domain="$1"
mode="${2:-lan}"
case "$mode" in lan|peers) ;; *) fail "mode '$mode': lan or peers" ;; esac
tag="ogs$$"
declare -A ipof=([a]=10.78.0.1 [b]=10.78.0.2 [c]=10.78.0.3)
extra_cleanup() { delete_hosts "$tag"; }
# multicast discovery leaves by eth0; with peers, no multicast route at all
if [ "$mode" = lan ]; then make_hosts "$tag" 10.78.0 multicast; else make_hosts "$tag" 10.78.0; fi

scenario="$SCEN/e1_homogeneous.yaml"
sec="$WORK/sec"
make_material "$sec" --vehicles 2
if [ "$mode" = lan ]; then
  net=(--domain "$domain" --lan --secure "$sec")
else
  net=(--domain "$domain" --peers "${ipof[a]},${ipof[b]},${ipof[c]}" --secure "$sec")
fi
"$SIM" --scenario "$scenario" --out "$WORK/sim" --quiet
# shellcheck disable=SC2034  # read by run_e1 (secure_lib.sh)
WORLD_PREFIX="ip netns exec ${tag}a"
# shellcheck disable=SC2034
AGENT_PREFIX_1="ip netns exec ${tag}b"
# shellcheck disable=SC2034
AGENT_PREFIX_2="ip netns exec ${tag}c"
attempt() {
  local out="$WORK/net$1"
  run_e1 "$out" direct "${net[@]}" || return $?
  chk csv-equal "$WORK/sim/trajectory.csv" "$out/trajectory.csv" 1e-9
  chk json "$out/summary.json" fallbacks == 0
  chk json "$out/summary.json" rejected_samples == 0
}
with_retries attempt
echo "secure, separate hosts: world on ${ipof[a]}, agents on ${ipof[b]} and ${ipof[c]}" \
  "($([ "$mode" = lan ] && echo multicast discovery || echo unicast initial peers), no discovery server): E1 reproduced"
