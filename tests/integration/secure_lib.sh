# shellcheck shell=bash
# Shared helpers of the DDS Security tests (sourced after lib.sh): the
# security material, probe participants, and stopping everything started.
PROBE="$BIN/tests/integration/og_dds_probe"
MAKE_SECURITY="$ROOT/deploy/security/make_security.sh"
[ -x "$PROBE" ] || fail "og_dds_probe not built ($PROBE): build the target og_dds_probe"
command -v openssl >/dev/null || skip "openssl is not installed"

started=()   # every background process this test started
stop_started() {
  local p
  # (a paused process gets the signal once resumed)
  for p in "${started[@]}"; do kill -TERM "$p" 2>/dev/null && kill -CONT "$p" 2>/dev/null || true; done
  for _ in $(seq 50); do
    local alive=0
    for p in "${started[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && return 0
    sleep 0.1
  done
  for p in "${started[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
}
extra_cleanup() { :; }  # a test may redefine it (namespaces)
trap 'rc=$?; stop_started; extra_cleanup; [ $rc -eq 0 ] && rm -rf "$WORK" || keep_work; exit $rc' EXIT

# chk ARGS...: an og_check assertion that fails the test (also where errexit
# is off, as in the attempts of with_retries)
chk() { "$CHECK" "$@" || fail "og_check $* does not hold"; }

# make_material DIR [make_security.sh options]
make_material() {
  local dir="$1"
  shift
  "$MAKE_SECURITY" "$dir" "$@" >"$WORK/make_security.log" 2>&1 ||
    { cat "$WORK/make_security.log"; fail "make_security.sh failed"; }
}

# start_probe NAME [og_dds_probe options]: runs until stop_probe NAME (at most
# 240 s); its report goes to $WORK/NAME.json, its output to $WORK/NAME.log
declare -A probe_pid=()
start_probe() {
  local name="$1"
  shift
  rm -f "$WORK/$name.json"
  "$PROBE" --seconds 240 --report "$WORK/$name.json" "$@" >"$WORK/$name.log" 2>&1 &
  probe_pid[$name]=$!
  started+=($!)
}
# stop_probe NAME: asks it to stop (SIGTERM), waits at most 10 s for its report
stop_probe() {
  local name="$1" p="${probe_pid[$1]}"
  kill -TERM "$p" 2>/dev/null || true
  for _ in $(seq 100); do
    kill -0 "$p" 2>/dev/null || break
    sleep 0.1
  done
  set +e
  wait "$p"
  local rc=$?
  set -e
  [ -f "$WORK/$name.json" ] || { tail -n 20 "$WORK/$name.log"; fail "probe $name wrote no report (exit $rc)"; }
  echo "probe $name: $(tr -d ' \n' <"$WORK/$name.json" | cut -c1-600)"
}
# probe_check NAME KEY OP VALUE: an assertion on a probe's report
probe_check() {
  local name="$1"
  shift
  "$CHECK" json "$WORK/$name.json" "$@" || fail "probe $name: $* does not hold"
}
# wait_probe_up NAME: until the probe's participant and endpoints exist (at
# most 10 s), so that it is there before the processes under test
wait_probe_up() {
  local p="${probe_pid[$1]}"
  for _ in $(seq 100); do
    grep -q "og_dds_probe: ready" "$WORK/$1.log" 2>/dev/null && return 0
    kill -0 "$p" 2>/dev/null || { tail -n 20 "$WORK/$1.log"; fail "probe $1 exited early"; }
    sleep 0.1
  done
  fail "probe $1 not ready after 10 s"
}

# --- a secure E1 run, and the Fast DDS 2.9.1 matching stall ---------------
# With several secure participants starting at once on 2 cores, Fast DDS
# 2.9.1 now and then leaves one pair of participants unmatched for good (the
# handshake or the key exchange between those two never completes; no error
# is logged). Measured here: about 1 run in 10 with five secure participants,
# rarely with three. The world then waits for an agent that never joins, or
# the step's samples never arrive and it falls back. Such an attempt is a
# "stall": it is stopped early and the scenario is tried again (at most
# STALL_ATTEMPTS times); anything else that goes wrong fails the test.
STALL=75
STALL_ATTEMPTS="${STALL_ATTEMPTS:-3}"
stalls=0

# run_e1 OUT HOW [world/agent options]: HOW "launch" runs deploy/launch.sh
# --secure (the options go to every process); "direct" starts og_world (join
# timeout 30 s) and one og_agent per vehicle itself, with the options and,
# for the agents, $AGENT_PREFIX_K (a command prefix per vehicle, e.g. `ip
# netns exec ns`) and $WORLD_PREFIX. Returns 0, $STALL, or fails the test.
run_e1() {
  local out="$1" how="$2"
  shift 2
  local scenario="$SCEN/e1_homogeneous.yaml" log="$out.log" wlog pids=() rc=0
  mkdir -p "$out"
  if [ "$how" = launch ]; then
    wlog="$out/logs/world.log"
    timeout -k 5 200 "$ROOT/deploy/launch.sh" --scenario "$scenario" --out "$out" "$@" \
      >"$log" 2>&1 &
    pids+=($!)
  else
    wlog="$out/world.log"
    # shellcheck disable=SC2086
    ${WORLD_PREFIX:-} timeout -k 5 200 "$WORLD" --scenario "$scenario" --out "$out" \
      --join-timeout 30 "$@" >"$wlog" 2>&1 &
    pids+=($!)
    local k prefix
    for k in 1 2; do
      prefix="AGENT_PREFIX_$k"
      # shellcheck disable=SC2086
      ${!prefix:-} timeout -k 5 200 "$AGENT" --scenario "$scenario" --vehicle "$k" "$@" \
        >"$out/car$k.log" 2>&1 &
      pids+=($!)
    done
  fi
  started+=("${pids[@]}")
  local stalled=0
  for _ in $(seq 2100); do  # at most 210 s (the processes end at 200 s)
    kill -0 "${pids[0]}" 2>/dev/null || break
    if grep -q "safe fallback control" "$wlog" 2>/dev/null; then stalled=1; break; fi
    sleep 0.1
  done
  if [ $stalled -eq 1 ]; then
    for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  fi
  set +e
  wait "${pids[0]}"
  rc=$?
  set -e
  # the agents leave by themselves after the episode; bounded wait, then stop them
  for _ in $(seq 50); do
    local alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  if [ $stalled -eq 1 ] || grep -q "join timeout" "$wlog" 2>/dev/null; then
    stalls=$((stalls + 1))
    echo "STALL: $(grep -m1 "safe fallback control\|join timeout" "$wlog" | sed 's/^.*\] //')" \
      "(Fast DDS 2.9.1 secure matching stall, see secure_lib.sh)"
    return $STALL
  fi
  [ $rc -eq 0 ] || { tail -n 30 "$log" "$wlog" 2>/dev/null; fail "the secure run in $out exited with $rc"; }
  return 0
}

# with_retries FUNCTION: runs FUNCTION ATTEMPT until it returns 0; a return of
# $STALL is tried again, at most $STALL_ATTEMPTS times in all. FUNCTION runs
# without errexit (bash ignores it in a function called with ||), so every
# check in it must fail the test itself (chk, probe_check, fail).
with_retries() {
  local f="$1" a rc
  for a in $(seq 1 "$STALL_ATTEMPTS"); do
    # errexit does not apply inside FUNCTION here: it checks explicitly
    rc=0
    "$f" "$a" || rc=$?
    [ $rc -eq 0 ] && { [ $stalls -eq 0 ] || echo "note: $stalls stalled attempt(s) before this one"; return 0; }
    [ $rc -eq $STALL ] || fail "attempt $a failed ($rc)"
    stop_started
    started=()
    echo "attempt $a stalled; trying again"
  done
  fail "$STALL_ATTEMPTS attempts stalled (Fast DDS 2.9.1 secure matching)"
}
