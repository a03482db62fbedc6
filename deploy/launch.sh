#!/usr/bin/env bash
# Launches the world and one agent per vehicle of a scenario as separate
# processes on this host, waits for the episode, and says where the record is.
#
#   deploy/launch.sh --scenario deploy/scenarios/e1_homogeneous.yaml --out out/e1
#
# Options:
#   --scenario FILE       scenario YAML (required)
#   --out DIR             record directory (default out/<scenario name>)
#   --clock MODE          lockstep (default) or realtime
#   --time-scale X        real time: simulated seconds per wall second (default 1)
#   --domain N            DDS domain (default 0)
#   --external K:Y        vehicle K is driven by og_external_driver towards booth lane y = Y
#   --cyclone-external K:Y  the same with og_cyclone_driver (agents/cyclone_driver.c, on
#                         Cyclone DDS; built only where Cyclone DDS is installed). It reads
#                         CYCLONEDDS_URI if set (e.g. file://$PWD/deploy/dds/cyclonedds.xml),
#                         else it uses the same loopback settings built in
#   --episodes N          run N episodes back to back (records in OUT/episode-NNNN)
#   --duration S          run episodes back to back for S wall seconds
#   --taskset CPUS        pin every process to these CPUs (taskset -c CPUS)
#   --bin DIR             where the binaries are (default build/)
#   --secure DIR          DDS Security material (deploy/security/make_security.sh DIR): the
#                         world runs as identity "world", the agent of vehicle K as "carK".
#                         Not with --external or --cyclone-external (the external drivers
#                         have no security support)
#                         nor with a discovery server (Fast DDS 2.9.1 cannot combine them)
#   --shared-solving on|off  on (default): the GiNOD agents split every step's subgames
#                         between them and share the solutions (idl/README.md); off: every
#                         agent solves every subgame itself
#   --pidfile FILE        write "ROLE PID" lines (world, car1, car2, ...) once all are started
#   -h, --help            this text
# Anything after `--` goes to every process (e.g. -- --profiles deploy/dds/profiles.xml).
# At the end of a single episode it prints where the record and the plot are and
# what happened (booth per car, minimum distance, collision, road and obstacle
# flags, deadline misses, fallbacks), read from OUT/summary.json.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${OG_BUILD_DIR:-$root/build}"
scenario="" out="" secure="" clock="lockstep" scale="1" domain="0" cpus="" episodes="1" duration="0"
pidfile="" shared="on"
declare -A external=() ext_bin=()
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scenario) scenario="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --clock) clock="$2"; shift 2 ;;
    --time-scale) scale="$2"; shift 2 ;;
    --domain) domain="$2"; shift 2 ;;
    --external) external["${2%%:*}"]="${2#*:}"; ext_bin["${2%%:*}"]=og_external_driver; shift 2 ;;
    --cyclone-external) external["${2%%:*}"]="${2#*:}"; ext_bin["${2%%:*}"]=og_cyclone_driver; shift 2 ;;
    --taskset) cpus="$2"; shift 2 ;;
    --episodes) episodes="$2"; shift 2 ;;
    --duration) duration="$2"; shift 2 ;;
    --bin) bin="$2"; shift 2 ;;
    --secure) secure="$2"; shift 2 ;;
    --pidfile) pidfile="$2"; shift 2 ;;
    --shared-solving) shared="$2"; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; exit 0 ;;
    --) shift; extra=("$@"); break ;;
    *) echo "launch: unknown option '$1' (see $0 --help)" >&2; exit 2 ;;
  esac
done
[ -n "$scenario" ] || { echo "launch: --scenario FILE is required" >&2; exit 2; }
[ -f "$scenario" ] || { echo "launch: scenario '$scenario' not found" >&2; exit 2; }
case "$shared" in on|off) ;; *) echo "launch: --shared-solving must be on or off, got '$shared'" >&2; exit 2 ;; esac
sec=()
if [ -n "$secure" ]; then
  [ -d "$secure" ] || { echo "launch: --secure '$secure': no such directory (make it with deploy/security/make_security.sh)" >&2; exit 2; }
  [ ${#external[@]} -eq 0 ] || { echo "launch: --secure cannot be combined with --external: og_external_driver does not support DDS Security (it would not be let in)" >&2; exit 2; }
  for a in "${extra[@]}"; do
    case "$a" in --discovery-server*)
      echo "launch: --secure cannot be combined with --discovery-server: Fast DDS 2.9.1 fails with security and a discovery server; use --lan or --peers" >&2; exit 2 ;;
    esac
  done
  secure="$(cd "$secure" && pwd)"
  sec=(--secure "$secure")
fi
# -L: the build folder (or its subfolders) may be symbolic links
for b in og_world og_agent "${ext_bin[@]}"; do
  f=$(find -L "$bin" -maxdepth 2 -name "$b" -type f -perm -u+x 2>/dev/null | head -n 1)
  [ -n "$f" ] || { echo "launch: $b not found under $bin: build first (deploy/build.sh)" >&2; exit 2; }
  declare "BIN_$b=$f"
done
vehicles=$("$BIN_og_world" --scenario "$scenario" --print-vehicles) || exit 2
name=$(basename "$scenario" .yaml)
out="${out:-$root/out/$name}"
# the logs are new files, as the record is (common/util/files.hpp): a log
# folder or name that is a symbolic link is refused, an earlier log removed
# rather than written into (--out itself may be a link to a folder)
refuse_link() {
  [ ! -L "$1" ] || { echo "launch: '$1' is a symbolic link: refusing to write through it" >&2; exit 2; }
}
refuse_link "$out/logs"
mkdir -p "$out/logs"
new_log() { refuse_link "$1"; rm -f "$1"; }
new_log "$out/logs/world.log"
while read -r k _; do new_log "$out/logs/car$k.log"; done <<<"$vehicles"
pin=()
[ -n "$cpus" ] && pin=(taskset -c "$cpus")
agent_extra=(--shared-solving "$shared")
if [ "$episodes" != "1" ] || [ "$duration" != "0" ]; then agent_extra+=(--stay); fi

# summary_lines FILE: what happened, from a summary.json (written by the world
# with a 2-space indent and sorted keys; plain awk: no jq or python needed)
summary_lines() {
  [ -f "$1" ] || return 1
  awk '
    function val(line) { sub(/^[^:]*: */, "", line); sub(/,$/, "", line); return line }
    /^  "vehicles": \[/ { inveh = 1; next }
    inveh && /^  \]/ { inveh = 0 }
    inveh && /^      "booth": / { booth[++n] = val($0) }
    inveh && /^      "passed": / { passed[n] = val($0) }
    /^  "[a-z_]+": [^[{]/ { k = $1; gsub(/[":]/, "", k); top[k] = val($0) }
    END {
      if (n == 0) exit 1
      line = ""
      for (i = 1; i <= n; i++)
        line = line sprintf("%scar %d booth %s%s", i > 1 ? ", " : "", i,
                            booth[i] == "null" ? "none" : booth[i],
                            passed[i] == "true" ? "" : " (not past the station at the end)")
      print "launch: booths  " line
      printf "launch: minimum distance %.2f m, collision %s, left the road %s, entered the station %s\n",
        top["min_distance"], top["collision"], top["road_departure"], top["obstacle_entered"]
      printf "launch: deadline misses %s, fallbacks %s, rejected samples %s, all passed %s\n",
        ("deadline_misses" in top) ? top["deadline_misses"] : "-",
        ("fallbacks" in top) ? top["fallbacks"] : "-",
        ("rejected_samples" in top) ? top["rejected_samples"] : "-", top["passed_all"]
    }' "$1"
}

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
}
trap cleanup EXIT INT TERM

"${pin[@]}" "$BIN_og_world" --scenario "$scenario" --out "$out" --clock "$clock" \
  --time-scale "$scale" --domain "$domain" --episodes "$episodes" --duration "$duration" \
  "${sec[@]}" "${extra[@]}" >"$out/logs/world.log" 2>&1 &
world=$!
roles=("world $world")
while read -r k vname policy; do
  if [ -n "${external[$k]:-}" ]; then
    drv="BIN_${ext_bin[$k]}"
    "${pin[@]}" "${!drv}" --vehicle "$k" --booth-y "${external[$k]}" \
      --domain "$domain" >"$out/logs/car$k.log" 2>&1 &
    echo "launch: vehicle $k ($vname): external driver ${ext_bin[$k]} towards y = ${external[$k]}"
  else
    "${pin[@]}" "$BIN_og_agent" --scenario "$scenario" --vehicle "$k" --domain "$domain" \
      "${sec[@]}" "${agent_extra[@]}" "${extra[@]}" >"$out/logs/car$k.log" 2>&1 &
    echo "launch: vehicle $k ($vname): og_agent, $policy"
  fi
  pids+=($!)
  roles+=("car$k $!")
done <<<"$vehicles"
if [ -n "$pidfile" ]; then
  # complete or absent: written aside, then renamed
  printf '%s\n' "${roles[@]}" >"$pidfile.tmp" && mv -f "$pidfile.tmp" "$pidfile"
fi
echo "launch: world pid $world, $clock clock, domain $domain${secure:+, DDS Security from $secure}, logs in $out/logs/"

tail -n +1 -f "$out/logs/world.log" --pid "$world" &
tailer=$!
set +e
wait "$world"
rc=$?
set -e
kill "$tailer" 2>/dev/null || true
# agents leave by themselves once the episode is over; give them a moment
for _ in $(seq 50); do
  alive=0
  for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
  [ $alive -eq 0 ] && break
  sleep 0.1
done
if [ $rc -eq 0 ] && { [ "$episodes" != "1" ] || [ "$duration" != "0" ]; }; then
  echo "launch: episodes complete: $(ls -d "$out"/episode-* | wc -l) records in $out/episode-*/"
elif [ $rc -eq 0 ]; then
  echo "launch: episode complete"
  echo "launch: record  $out/trajectory.csv"
  echo "launch: summary $out/summary.json"
  echo "launch: plot    $out/episode.png"
  summary_lines "$out/summary.json" || echo "launch: (summary.json could not be read)"
else
  echo "launch: the world exited with status $rc; see $out/logs/" >&2
fi
exit $rc
