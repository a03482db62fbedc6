#!/usr/bin/env bash
# og_bridge beside a lockstep E1 over DDS, under load: five Foxglove clients
# (FoxgloveClient of @foxglove/ws-protocol), one of which never reads. The
# record is bit-identical to a run without the bridge; each reading client
# got every step once on /scene with the record's poses (1e-6) and colours,
# every /scene message validates against foxglove.SceneUpdate of
# @foxglove/schemas and against the schema the bridge advertised; a client
# channel and unknown operations are refused with a status message; the
# bridge's peak memory stays under BRIDGE_MAX_RSS_MB. Then a second bridged
# run with a publisher of bad samples: the bridge drops and counts them.
#   bridge_live.sh DOMAIN
source "$(dirname "$0")/lib.sh"
source "$(dirname "$0")/bridge_lib.sh"
domain="$1"
scen="$SCEN/e1_homogeneous.yaml"
BRIDGE_MAX_RSS_MB="${BRIDGE_MAX_RSS_MB:-120}"

"$ROOT/deploy/launch.sh" --scenario "$scen" --out "$WORK/base" --domain "$domain" \
  >"$WORK/base.log" 2>&1 || { tail -n 20 "$WORK/base.log"; fail "the run without the bridge failed"; }

start_bridge bridge --scenario "$scen" --domain "$domain" --stats 1
pids=()
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/c1.json" \
  --validate --probe --timeout 200 &
pids+=($!)
for c in 2 3 4; do
  node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/c$c.json" \
    --timeout 200 &
  pids+=($!)
done
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/stalled.json" \
  --stall --timeout 200 &
stalled=$!
wait_clients "$WORK/bridge.log" 5
# the bridge's memory, every 0.2 s while it runs (bounded by its lifetime)
( while kill -0 "$BRIDGE_PID" 2>/dev/null; do
    awk '/^VmRSS:/ { print $2 }' "/proc/$BRIDGE_PID/status" 2>/dev/null || true
    sleep 0.2
  done ) >"$WORK/rss.txt" &
sampler=$!
run_watched "$scen" "$WORK/run" "$domain" "$WORK/bridge.log"
for p in "${pids[@]}"; do wait "$p" || fail "a reading client failed (see $WORK/c*.json)"; done
hwm=$(awk '/^VmHWM:/ { print $2 }' "/proc/$BRIDGE_PID/status")
stop_bridge
kill "$stalled" 2>/dev/null || true
wait "$stalled" 2>/dev/null || true
wait "$sampler" 2>/dev/null || true

cmp "$WORK/base/trajectory.csv" "$WORK/run/trajectory.csv" ||
  fail "the record with the bridge differs from the one without"
echo "record: bit-identical with and without the bridge ($(($(wc -l <"$WORK/run/trajectory.csv") - 1)) steps)"
for c in 1 2 3 4; do
  node "$BRIDGE_JS/check_poses.js" "$WORK/c$c.json" "$WORK/run/trajectory.csv" ||
    fail "client $c: /scene does not match the record"
done
node - "$WORK/c1.json" <<'JS' || fail "client 1's checks failed"
const got = JSON.parse(require("fs").readFileSync(process.argv[2], "utf8"));
const want = { "/scene": "foxglove.SceneUpdate", "/episode": "og.Episode", "/world_state": "og.WorldState",
               "/vehicles/1/opinion": "og.Opinion", "/vehicles/2/opinion": "og.Opinion" };
let bad = 0;
const fail = (m) => { console.error("FAIL: " + m); ++bad; };
const chans = Object.fromEntries(got.channels.map((c) => [c.topic, c]));
for (const [t, s] of Object.entries(want)) {
  if (!chans[t]) fail("channel " + t + " not advertised");
  else if (chans[t].schemaName !== s || chans[t].encoding !== "json") fail(t + ": " + JSON.stringify(chans[t]));
}
if (got.channels.length !== Object.keys(want).length) fail("channels: " + JSON.stringify(got.channels));
if (got.invalid.length) fail(got.invalid.length + " messages fail their schema, first: " + got.invalid[0]);
const scenes = Object.keys(got.scenes).length;
if (got.validate.official < scenes || got.validate.official < 130) fail("only " + got.validate.official + " /scene messages validated");
const refusals = got.status_messages.filter((s) => s.level === 2);
if (refusals.length !== 3) fail("expected 3 refusals, got " + JSON.stringify(got.status_messages));
if (!refusals.some((s) => /advertise/.test(s.message))) fail("the client channel was not refused by name");
if (!refusals.some((s) => /getParameters/.test(s.message))) fail("the unknown operation was not refused by name");
for (const t of ["/vehicles/1/opinion", "/vehicles/2/opinion"]) if (!(got.opinions[t] >= 130)) fail(t + ": " + got.opinions[t] + " messages");
const last = got.statuses[got.statuses.length - 1];
if (last.status !== "finished") fail("last /episode status " + JSON.stringify(last));
if (got.errors.length) fail("errors: " + got.errors.join("; "));
console.log("client 1: " + got.channels.length + " channels, " + got.validate.official + " /scene messages valid against foxglove.SceneUpdate, " +
            got.validate.advertised + " messages against the advertised schemas, " + refusals.length + " requests refused");
process.exit(bad ? 1 : 0);
JS
last=$(grep "clients, .* dropped" "$WORK/bridge.log" | tail -n 1)
echo "${last#*] }  (an E1 fits in the stalled client's socket buffers; bridge_replay fills them)"
peak=$(sort -n "$WORK/rss.txt" | tail -n 1)
echo "bridge memory: peak RSS ${hwm:-?} kB (VmHWM), largest sample ${peak:-?} kB; bound ${BRIDGE_MAX_RSS_MB} MB"
[ -n "$hwm" ] && [ "$hwm" -le $((BRIDGE_MAX_RSS_MB * 1024)) ] || fail "the bridge's memory exceeded ${BRIDGE_MAX_RSS_MB} MB"

# bad samples in the vehicles' partitions: dropped, counted, the episode shown
start_bridge bad --scenario "$scen" --domain "$domain"
node "$BRIDGE_JS/client.js" --url "ws://127.0.0.1:$BRIDGE_PORT" --out "$WORK/bad.json" --timeout 200 &
client=$!
wait_clients "$WORK/bad.log" 1
"$BIN/tests/integration/og_inject" --scenario "$scen" --domain "$domain" --at-step 20 \
  --report "$WORK/inject.json" &
inject=$!
run_watched "$scen" "$WORK/bad" "$domain" "$WORK/bad.log"
wait "$inject" || fail "og_inject failed"
wait "$client" || fail "the client of the run with bad samples failed"
stop_bridge
node "$BRIDGE_JS/check_poses.js" "$WORK/bad.json" "$WORK/bad/trajectory.csv"
dropped=$(sed -n 's/.*world states taken, \([0-9]*\) samples dropped.*/\1/p' "$WORK/bad.log")
# NaN and Inf controls, NaN and Inf opinions, too many and too long opinions
[ -n "$dropped" ] && [ "$dropped" -ge 5 ] || fail "the bridge dropped ${dropped:-no} bad samples, expected 5 or more"
grep -q "dropped a sample (malformed opinion" "$WORK/bad.log" || fail "no malformed opinion named in the log"
echo "bad samples: the bridge dropped $dropped and showed every step"
