#!/usr/bin/env bash
# What a flood from another participant on this host costs the honest
# processes: E1 in real time (deploy/launch.sh --clock realtime, time scale
# 1 unless TIME_SCALE is set) with a flooding process started before it and
# running throughout. Prints one row per flood: the samples the flooder
# wrote (or datagrams it sent), the world's deadline misses, fallbacks,
# late controls and rejected samples, the CPU the flooder used and the CPU
# of the world and the agents (user + sys over the run). Floods:
#   none      no flood (the reference)
#   ahead     well-formed opinions for step k + 1000 signed as car 2's agent
#             (og_dds_probe --impersonate), in car 2's partition
#   controls  controls under a new made-up agent id each (the world rejects
#             them all), in car 2's partition
#   garbage   malformed samples of every topic (og_garbage) in both partitions
#   spray     raw RTPS datagrams to every port of the domain (og_garbage --spray)
# RATE (default 15000) is the samples a second the flooder aims at; it
# writes RATE / 1000 every millisecond, as fast as it can.
#
#   tests/bench/flood.sh [FLOOD ...]            (default: none ahead controls)
#   SECURE=1 tests/bench/flood.sh ...           the run under DDS Security; the
#                                               flooder has no security material
#                                               (no permission at all)
#   tests/bench/flood.sh -h | --help             this text
# Run it with nothing else on the machine; the figures are this machine's.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
domain="${DOMAIN:-79}"
scale="${TIME_SCALE:-1}"
rate="${RATE:-15000}"
burst=$(( rate / 1000 > 0 ? rate / 1000 : 1 ))
scen="$root/deploy/scenarios/e1_homogeneous.yaml"
floods=("$@")
[ ${#floods[@]} -gt 0 ] || floods=(none ahead controls)
sec=()
if [ "${SECURE:-0}" = 1 ]; then
  "$root/deploy/security/make_security.sh" "$work/sec" --vehicles 2 >"$work/sec.log" 2>&1
  sec=(--secure "$work/sec")
fi
print(d if d != {} else "-")' "$1" "$2"
}
probe="$bin/tests/integration/og_dds_probe"
garbage="$bin/tests/integration/og_garbage"
printf '| %-8s | %-6s | %-16s | %-6s | %-9s | %-4s | %-8s | %-11s | %-10s |\n' flood mode \
  "flooder wrote" misses fallbacks late rejected "flooder CPU" "run CPU"
for f in "${floods[@]}"; do
  rep="$work/$f.json"
  rm -f "$rep"
  common=(--domain "$domain" --vehicle 2 --scenario "$scen" --period-ms 1 --burst "$burst"
    --seconds 600 --report "$rep")
  case "$f" in
    none) background="" ;;
    ahead) "$probe" "${common[@]}" --subscribe-state --impersonate --forge opinion \
             --step-ahead 1000 >"$work/$f.log" 2>&1 & background=$! ;;
    controls) "$probe" "${common[@]}" --subscribe-state --vary-id --forge control \
                >"$work/$f.log" 2>&1 & background=$! ;;
    garbage) "$garbage" --domain "$domain" --vehicle 1 2 --period-ms 1 \
               --burst "$(( burst / 10 > 0 ? burst / 10 : 1 ))" --seconds 600 --report "$rep" \
               >"$work/$f.log" 2>&1 & background=$! ;;
    spray) "$garbage" --domain "$domain" --vehicle 2 --topics opinion --opinion-kinds empty \
             --period-ms 1 --spray "$(( burst / 17 > 0 ? burst / 17 : 1 ))" --seconds 600 \
             --report "$rep" >"$work/$f.log" 2>&1 & background=$! ;;
    *) echo "unknown flood '$f'" >&2; exit 2 ;;
  esac
  sleep 2  # the flooder up and discovered before the run starts
  out="$work/run-$f"
  TIMEFORMAT='%U %S'
  t=$( { time "$root/deploy/launch.sh" --scenario "$scen" --out "$out" --domain "$domain" \
           --clock realtime --time-scale "$scale" "${sec[@]}" >"$work/$f.run.log" 2>&1 || true; } 2>&1 )
  run_cpu=$(echo "$t" | awk '{ printf "%.1f s", $1 + $2 }')
  wrote="-" cpu="-"
  if [ -n "$background" ]; then
    ticks=$(awk '{ print $14 + $15 }' "/proc/$background/stat" 2>/dev/null || echo 0)
    kill -TERM "$background" 2>/dev/null || true
    wait "$background" 2>/dev/null || true
    background=""
    cpu="$(awk -v t="$ticks" -v hz="$(getconf CLK_TCK)" 'BEGIN { printf "%.1f s", t / hz }')"
    case "$f" in
      ahead) wrote="$(field "$rep" writers.opinion.written)" ;;
      controls) wrote="$(field "$rep" writers.control.written)" ;;
      garbage) wrote="$(python3 -c 'import json,sys
print(sum(v["written"] for k, v in json.load(open(sys.argv[1])).items() if k != "spray"))' "$rep")" ;;
      spray) wrote="$(field "$rep" spray.sent) datagrams" ;;
    esac
  fi
  s="$out/summary.json"
  if [ -f "$s" ]; then
    printf '| %-8s | %-6s | %-16s | %-6s | %-9s | %-4s | %-8s | %-11s | %-10s |\n' "$f" \
      "$([ ${#sec[@]} -gt 0 ] && echo secure || echo plain)" "$wrote" \
      "$(field "$s" deadline_misses)" "$(field "$s" fallbacks)" "$(field "$s" late_controls)" \
      "$(field "$s" rejected_samples)" "$cpu" "$run_cpu"
  else
    echo "| $f | no summary: $(tail -n 1 "$work/$f.run.log") |"
  fi
done
