# Shared helpers of the integration tests (sourced). Every test works in a
# fresh temporary directory and stops whatever it started.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BIN="${OG_BUILD_DIR:-$ROOT/build}"
CHECK="$BIN/tests/integration/og_check"
SIM="$BIN/world/og_sim"
WORLD="$BIN/world/og_world"
AGENT="$BIN/agents/og_agent"
EXTERNAL="$BIN/agents/og_external_driver"
SCEN="$ROOT/deploy/scenarios"
WORK="$(mktemp -d "${TMPDIR:-/tmp}/og-test.XXXXXX")"
keep_work() { echo "test files kept in $WORK"; }
trap 'rc=$?; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT

# wait_rows FILE N: wait (at most 60 s) until trajectory FILE holds N steps;
# sets ROWS to the number it holds
wait_rows() {
  local i
  for i in $(seq 600); do
    ROWS=$(($(wc -l <"$1" 2>/dev/null || echo 1) - 1))
    [ "$ROWS" -ge "$2" ] && return 0
    sleep 0.1
  done
  fail "the episode did not reach step $2 ($1 holds $ROWS)"
}

# make_hosts TAG PREFIX [multicast]: test hosts TAGa, TAGb, TAGc (network
# namespaces, addresses PREFIX.1, .2, .3 on eth0) joined by veth pairs to a
# bridge in namespace TAGsw: a subnet that exists only inside them. With
# "multicast", a multicast route through eth0. Skips the test where
# namespaces cannot be made. delete_hosts TAG removes everything.
HOSTS=(a b c)
make_hosts() {
  local tag="$1" prefix="$2" mcast="${3:-}" h ns i=0
  ip netns add "${tag}sw" 2>/dev/null || skip "cannot create network namespaces here (ip netns add failed)"
  ip -n "${tag}sw" link add br0 type bridge
  ip -n "${tag}sw" link set br0 up
  for h in "${HOSTS[@]}"; do
    i=$((i + 1))
    ns="${tag}$h"
    ip netns add "$ns"
    ip link add "${tag}$h" type veth peer name "${tag}${h}p"
    ip link set "${tag}$h" netns "$ns"
    ip link set "${tag}${h}p" netns "${tag}sw"
    ip -n "${tag}sw" link set "${tag}${h}p" master br0 up
    ip -n "$ns" link set "${tag}$h" name eth0
    ip -n "$ns" addr add "$prefix.$i/24" dev eth0
    ip -n "$ns" link set eth0 up
    ip -n "$ns" link set lo up
    if [ "$mcast" = multicast ]; then ip -n "$ns" route add 224.0.0.0/4 dev eth0; fi
  done
}
delete_hosts() {
  local h p
  # first every process still in a namespace: a wrapper killed by pid (such
  # as the fastdds tool, which starts fast-discovery-server as its child)
  # can leave its children running there, and deleting the namespace does
  # not stop them
  for h in "${HOSTS[@]}" sw; do
    for p in $(ip netns pids "$1$h" 2>/dev/null); do kill "$p" 2>/dev/null || true; done
  done
  sleep 0.2
  for h in "${HOSTS[@]}" sw; do
    for p in $(ip netns pids "$1$h" 2>/dev/null); do kill -9 "$p" 2>/dev/null || true; done
  done
  for h in "${HOSTS[@]}"; do ip netns del "$1$h" 2>/dev/null || true; done
  ip netns del "$1sw" 2>/dev/null || true
}

# netns_test TAG PREFIX: for a test of hosts in network namespaces: skips
# unless this machine can make them (root, iproute2) and has fastdds (the
# discovery server), makes the hosts (make_hosts TAG PREFIX), and at exit
# stops every process whose pid is in NETNS_PIDS and removes the hosts.
# discovery_server HOST: a Fast DDS discovery server on HOST's address
# (PREFIX.1 for host a), port 11811, its log ds.log; DS is its locator.
# netns_world HOST SCENARIO OUT JOIN_TIMEOUT: og_world in HOST through that
# server (log world.log), its pid in WORLD_PID; netns_agent HOST SCENARIO V:
# vehicle V's og_agent in HOST through it (log carV.log).
NETNS_PIDS=()
netns_test() {
  [ "$(id -u)" -eq 0 ] || skip "network namespaces need root (running as uid $(id -u))"
  command -v ip >/dev/null || skip "iproute2 (ip) is not installed"
  command -v fastdds >/dev/null || skip "fastdds (fastdds-tools) is not installed"
  NETNS_TAG="$1" NETNS_PREFIX="$2"
  trap 'rc=$?; netns_cleanup; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT
  make_hosts "$NETNS_TAG" "$NETNS_PREFIX"
}
netns_cleanup() {
  local p
  for p in "${NETNS_PIDS[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 0.2
  delete_hosts "$NETNS_TAG"
}
discovery_server() {
  local i=1 h
  for h in "${HOSTS[@]}"; do [ "$h" = "$1" ] && break; i=$((i + 1)); done
  DS="$NETNS_PREFIX.$i:11811"
  ip netns exec "$NETNS_TAG$1" fastdds discovery -i 0 -l "$NETNS_PREFIX.$i" -p 11811 \
    >"$WORK/ds.log" 2>&1 &
  NETNS_PIDS+=($!)
  sleep 0.5
}
netns_world() {
  ip netns exec "$NETNS_TAG$1" "$WORLD" --scenario "$2" --out "$3" --discovery-server "$DS" \
    --join-timeout "$4" >"$WORK/world.log" 2>&1 &
  WORLD_PID=$!
  NETNS_PIDS+=($WORLD_PID)
}
netns_agent() {
  ip netns exec "$NETNS_TAG$1" "$AGENT" --scenario "$2" --vehicle "$3" --discovery-server "$DS" \
    >"$WORK/car$3.log" 2>&1 &
  NETNS_PIDS+=($!)
}

# wait_world PID LOG: wait for the world process; fail (with its log's tail)
# unless it completed its episode
wait_world() {
  local rc
  set +e
  wait "$1"
  rc=$?
  set -e
  [ $rc -eq 0 ] || { tail -n 20 "$2"; fail "the world exited with $rc"; }
}

# skip: ctest maps exit code 77 to "skipped" (SKIP_RETURN_CODE)
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }

# calibrate_scale SCENARIO DOMAIN [launch.sh options...]: what this machine
# needs, now, for a step of SCENARIO, and the real-time time scale that gives
# it that with room to spare. Runs the scenario in lockstep with launch.sh (the
# same processes and options as the real-time run, e.g. --taskset) and reads
# its summary.json: the median wall time of a step (planning and
# communication) and the slowest agent's planning, 99th percentile. A step
# needs the larger of the two; the real-time period (dt / scale) is made
# CALIBRATION_MARGIN (3) times that, at most dt (scale 1) and at least
# dt / CALIBRATION_MIN_SCALE (0.1). Sets SCALE and prints what it measured and
# chose. So a real-time test checks the protocol (every step once, no deadline
# missed, no fallback the code causes), not how fast or how busy this machine
# is: absolute real-time figures are benchmarks' (tests/bench/scaling.sh).
# The lockstep run may take CALIBRATION_TIMEOUT seconds (600) at most.
CALIBRATION_MARGIN="${CALIBRATION_MARGIN:-3}"
CALIBRATION_MIN_SCALE="${CALIBRATION_MIN_SCALE:-0.1}"
CALIBRATION_TIMEOUT="${CALIBRATION_TIMEOUT:-600}"
calibrate_scale() {
  local scen="$1" dom="$2" j vals
  shift 2
  rm -rf "$WORK/calibration"
  timeout -k 5 "$CALIBRATION_TIMEOUT" "$ROOT/deploy/launch.sh" --scenario "$scen" \
    --out "$WORK/calibration" --domain "$dom" --clock lockstep "$@" >"$WORK/calibration.log" 2>&1 ||
    { tail -n 20 "$WORK/calibration.log"; fail "the lockstep calibration run failed (or took over ${CALIBRATION_TIMEOUT} s)"; }
  j="$WORK/calibration/summary.json"
  # dt, step_wall_ms_median and step_time_ms.p99 (written with a 2-space indent)
  vals=$(awk '
    function val(line) { sub(/^[^:]*: */, "", line); sub(/,$/, "", line); return line + 0 }
    /^  "dt": / { dt = val($0) }
    /^  "step_wall_ms_median": / { wall = val($0) }
    /^  "step_time_ms": / { inst = 1; next }
    inst && /^  }/ { inst = 0 }
    inst && /^    "p99": / { p99 = val($0) }
    END { if (dt > 0 && wall > 0) print dt, wall, p99 + 0 }' "$j")
  [ -n "$vals" ] || fail "calibration: no dt or step_wall_ms_median in $j"
  read -r CAL_DT CAL_WALL CAL_PLAN <<<"$vals"
  read -r CAL_NEED CAL_PERIOD SCALE <<<"$(awk -v dt="$CAL_DT" -v w="$CAL_WALL" -v p="$CAL_PLAN" \
    -v m="$CALIBRATION_MARGIN" -v lo="$CALIBRATION_MIN_SCALE" 'BEGIN {
      need = w > p ? w : p
      s = dt * 1000 / (m * need)
      s = int(s * 100) / 100
      if (s > 1) s = 1
      if (s < lo) s = lo
      printf "%.1f %.0f %g\n", need, dt * 1000 / s, s }')"
  echo "calibration: lockstep step on this machine now: wall median ${CAL_WALL} ms," \
    "slowest planning p99 ${CAL_PLAN} ms -> a step needs ${CAL_NEED} ms;" \
    "budget ${CALIBRATION_MARGIN}x that: time scale ${SCALE} (step period ${CAL_PERIOD} ms, dt $(awk -v d="$CAL_DT" 'BEGIN { print d * 1000 }') ms)"
}

# check_realtime FILE: the real-time counters of a summary.json (or soak.json):
# every step once is checked by the caller; here no fallback at all, and at
# most MISSES_ALLOWED deadline misses and late controls: 1 per 100 steps, at
# least 1. A machine that stalls a process for a step period now and then (a
# loaded host, a virtual CPU descheduled) makes one control late, and the world
# reuses the step before's (a deadline miss): that is the protocol working, and
# no time scale can rule such a stall out. A late control two steps running is
# a fallback, and that, or misses in every step or so, is the code's.
check_realtime() {
  local f="$1" steps
  steps=$(awk '/^  "steps": / { v = $2; sub(/,$/, "", v); print v + 0 }' "$f")
  [ -n "$steps" ] || fail "no steps in $f"
  MISSES_ALLOWED=$(( steps / 100 > 1 ? steps / 100 : 1 ))
  echo "real time: $steps steps; deadline misses and late controls allowed: $MISSES_ALLOWED"
  "$CHECK" json "$f" fallbacks == 0
  "$CHECK" json "$f" deadline_misses '<=' "$MISSES_ALLOWED"
  "$CHECK" json "$f" late_controls '<=' "$MISSES_ALLOWED"
}
