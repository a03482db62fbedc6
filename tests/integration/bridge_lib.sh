# Helpers of the bridge tests (sourced after lib.sh): og_bridge, the node
# packages npm_setup.sh installed into the build tree, and a bridge started
# on a free loopback port.
BRIDGE="$BIN/world/bridge/og_bridge"
BRIDGE_JS="$ROOT/tests/integration/bridge"
[ -x "$BRIDGE" ] || skip "og_bridge not built (libwebsocketpp-dev and libasio-dev missing?)"
command -v node >/dev/null || skip "node missing (deploy/setup.sh installs nodejs)"
export NODE_PATH="$BIN/tests/integration/bridge_npm/node_modules"
[ -d "$NODE_PATH/@foxglove/ws-protocol" ] ||
  skip "the node packages are not installed (the bridge_npm_setup test installs them)"

# start_bridge NAME ARGS...: og_bridge on 127.0.0.1, any free port, in the
# background; sets BRIDGE_PID and BRIDGE_PORT (from its log, within 20 s)
start_bridge() {
  local name="$1" i
  shift
  "$BRIDGE" --listen 127.0.0.1:0 "$@" >"$WORK/$name.log" 2>&1 &
  BRIDGE_PID=$!
  BRIDGE_PORT=""
  for i in $(seq 200); do
    BRIDGE_PORT=$(sed -n 's|.*serving ws://127\.0\.0\.1:\([0-9]*\) .*|\1|p' "$WORK/$name.log" | head -n 1)
    [ -n "$BRIDGE_PORT" ] && return 0
    kill -0 "$BRIDGE_PID" 2>/dev/null || { cat "$WORK/$name.log"; fail "og_bridge ($name) exited"; }
    sleep 0.1
  done
  cat "$WORK/$name.log"
  fail "og_bridge ($name) did not say its port within 20 s"
}

# stop_bridge: SIGTERM, and its exit status must be 0
stop_bridge() {
  local rc=0
  kill -TERM "$BRIDGE_PID" 2>/dev/null || true
  wait "$BRIDGE_PID" || rc=$?
  [ $rc -eq 0 ] || fail "og_bridge exited with $rc"
}

# wait_clients LOG N: until the bridge's log says N clients connected (10 s)
wait_clients() {
  local i
  for i in $(seq 100); do
    [ "$(grep -c 'connected from' "$1")" -ge "$2" ] && return 0
    sleep 0.1
  done
  fail "fewer than $2 clients connected to the bridge"
}

# run_watched SCENARIO OUT DOMAIN LOG [WORLD OPTIONS]: an episode as launch.sh runs it
# (og_world, then one og_agent per vehicle with --shared-solving on), but the
# agents start only once the bridge of LOG has seen the world waiting, so
# that the bridge's reader is matched before step 0 (a bridge that joins
# later shows the episode from where it joined). Waits for the world.
run_watched() {
  local scen="$1" out="$2" dom="$3" log="$4" i world seen
  shift 4
  seen=$(grep -c "waiting at step 0" "$log" || true)
  mkdir -p "$out"
  "$WORLD" --scenario "$scen" --out "$out" --domain "$dom" "$@" >"$out/world.log" 2>&1 &
  world=$!
  for i in $(seq 301); do
    [ "$(grep -c "waiting at step 0" "$log" || true)" -gt "$seen" ] && break
    kill -0 "$world" 2>/dev/null || { cat "$out/world.log"; fail "the world exited"; }
    [ "$i" -le 300 ] || fail "the bridge did not see the world waiting within 30 s"
    sleep 0.1
  done
  for i in $("$WORLD" --scenario "$scen" --print-vehicles | awk '{ print $1 }'); do
    "$AGENT" --scenario "$scen" --vehicle "$i" --domain "$dom" --shared-solving on \
      >"$out/car$i.log" 2>&1 &
  done
  wait_world "$world" "$out/world.log"
}
