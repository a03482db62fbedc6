#!/usr/bin/env bash
# og_bridge --replay of an E1 record (og_sim's): a Foxglove client gets the
# record's poses at every step, once, every /scene valid against
# foxglove.SceneUpdate; the browser page in headless Chromium draws the cars
# where the record says (pixels of their booth colours at their recorded
# positions) with no error in its console; the screenshot is kept as
# BUILD/tests/integration/bridge_view.png (deploy/figures/bridge_view.png is
# a copy of one). Bad input: a missing or malformed --replay file and a port
# in use are errors that name them; a client past --max-clients is refused.
#   bridge_replay.sh
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/bridge_lib.sh"
scen="$SCEN/e1_homogeneous.yaml"
"$SIM" --scenario "$scen" --out "$WORK/sim" --quiet
rec="$WORK/sim/trajectory.csv"

# bad input: exit 2, and the message names what is wrong
expect_error() {  # expect_error WHAT PATTERN ARGS...
  local what="$1" pattern="$2" rc=0
  shift 2
  "$BRIDGE" "$@" >"$WORK/err.log" 2>&1 || rc=$?
  [ $rc -eq 2 ] || { cat "$WORK/err.log"; fail "$what: exit $rc, expected 2"; }
  grep -q -- "$pattern" "$WORK/err.log" || { cat "$WORK/err.log"; fail "$what: no '$pattern' in the message"; }
  echo "$what: $(head -n 1 "$WORK/err.log")"
}
expect_error "missing record" "$WORK/none.csv" --scenario "$scen" --replay "$WORK/none.csv"
head -n 5 "$rec" >"$WORK/bad.csv"
echo "3,0.6,1,2,oops" >>"$WORK/bad.csv"
expect_error "malformed record" "bad.csv' line 6" --scenario "$scen" --replay "$WORK/bad.csv"
expect_error "another scenario's record" "header" --scenario "$SCEN/three_cars.yaml" --replay "$rec"
expect_error "bad --listen" "not ADDR:PORT" --scenario "$scen" --listen "localhost"

# the replay, with one client allowed: a second is refused; a second bridge
# on its port is an error naming the port
start_bridge replay --scenario "$scen" --replay "$rec" --rate 10 --max-clients 1
expect_error "port in use" "127.0.0.1:$BRIDGE_PORT" --scenario "$scen" --replay "$rec" \
  --listen "127.0.0.1:$BRIDGE_PORT"
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/replay.json" \
  --validate --timeout 120 &
client=$!
wait_clients "$WORK/replay.log" 1
node - "ws://127.0.0.1:$BRIDGE_PORT" <<'JS' || fail "a client past --max-clients was not refused"
const WebSocket = require("ws");
const ws = new WebSocket(process.argv[2], ["foxglove.websocket.v1"]);
const t = setTimeout(() => { console.error("no answer"); process.exit(1); }, 10000);
ws.on("unexpected-response", (req, res) => {
  console.log("second client: HTTP " + res.statusCode);
  clearTimeout(t); process.exit(res.statusCode === 503 ? 0 : 1);
});
ws.on("open", () => { console.error("second client accepted"); process.exit(1); });
ws.on("error", () => {});
JS
wait "$client" || fail "the replay's client failed"
wait "$BRIDGE_PID" || fail "the replay did not end with exit 0"
grep -q "refused a client" "$WORK/replay.log" || fail "the refusal is not in the bridge's log"
node "$BRIDGE_JS/check_poses.js" "$WORK/replay.json" "$rec" || fail "the replay's /scene does not match the record"
node -e '
const g = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
if (g.invalid.length || g.validate.official < 130) { console.error("FAIL: " + g.validate.official + " valid, " + g.invalid[0]); process.exit(1); }
console.log("replay: " + g.validate.official + " /scene messages valid against foxglove.SceneUpdate");' "$WORK/replay.json"

# a client that never reads, beside one that does, during a fast looping
# replay: the stalled one's queue fills (its oldest messages dropped and
# counted), the bridge's memory stays bounded, and the reading client gets
# every step of every round
start_bridge loop --scenario "$scen" --replay "$rec" --rate 50 --loop --client-buffer 65536 --stats 1
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/stalled.json" --stall \
  --duration 12 &
stalled=$!
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/reader.json" \
  --duration 10 || fail "the reading client failed"
hwm=$(awk '/^VmHWM:/ { print $2 }' "/proc/$BRIDGE_PID/status")
stop_bridge
wait "$stalled" || true
last=$(grep "clients, .* dropped" "$WORK/loop.log" | tail -n 1)
echo "${last#*] }"
dropped=$(echo "$last" | sed -n 's/.* \([0-9]*\) dropped$/\1/p')
[ -n "$dropped" ] && [ "$dropped" -gt 0 ] ||
  fail "no message dropped for the client that never reads: its queue was not bounded, or not filled"
node -e '
const g = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
const full = Object.values(g.scene_count).filter((n) => n >= 3).length;
console.log("reading client: " + g.scenes_total + " /scene messages, " + g.gaps + " gaps, " + full + " steps seen 3 times or more");
if (g.gaps !== 0 || full < 130) process.exit(1);' "$WORK/reader.json" ||
  fail "the reading client lost messages beside the stalled one"
echo "bridge memory with a stalled client: peak RSS $hwm kB"
[ "$hwm" -le $((120 * 1024)) ] || fail "the bridge's memory exceeded 120 MB"

# the browser page during a replay
start_bridge view --scenario "$scen" --replay "$rec" --rate 4
shot="$BIN/tests/integration/bridge_view.png"
timeout 150 node "$BRIDGE_JS/view.js" --url "http://127.0.0.1:$BRIDGE_PORT/" --csv "$rec" --step 60 \
  --shot "$shot" || fail "the browser view does not show the record"
wait "$BRIDGE_PID" || fail "the browser's replay did not end with exit 0"
