// A Foxglove client of og_bridge (FoxgloveClient of @foxglove/ws-protocol on
// ws): connects, checks the advertised channels and their schemas,
// subscribes to every channel and writes what it received to --out as JSON:
// the car poses of every /scene message by step, how often each step came,
// the /episode statuses, schema failures, the answers to refused requests.
//
//   node client.js --url ws://127.0.0.1:8765 --out got.json --vehicles 2
//       [--until finished|SECONDS] [--timeout S] [--stall] [--probe] [--validate]
"use strict";
const fs = require("fs");
const WebSocket = require("ws");
const { FoxgloveClient } = require("@foxglove/ws-protocol");

const args = process.argv.slice(2);
const opt = { url: "", out: "", vehicles: 2, timeout: 120, duration: 0, stall: false, probe: false, validate: false };
for (let i = 0; i < args.length; ++i) {
  const a = args[i];
  if (a === "--stall" || a === "--probe" || a === "--validate") opt[a.slice(2)] = true;
  else if (["--url", "--out", "--vehicles", "--timeout", "--duration"].includes(a)) opt[a.slice(2)] = args[++i];
  else { console.error("client.js: unknown argument " + a); process.exit(2); }
}
opt.vehicles = Number(opt.vehicles);
opt.timeout = Number(opt.timeout);
opt.duration = Number(opt.duration);

// gaps: /scene messages whose step is neither the one before + 1 nor 0 (a
// replay starting again): a message lost on the way
const result = { channels: [], scenes: {}, scene_count: {}, opinions: {}, statuses: [],
                 invalid: [], status_messages: [], errors: [], finished: false,
                 scenes_total: 0, gaps: 0, last_step: null };
let validateScene = null, validateAdvertised = {};
if (opt.validate) {
  const Ajv = require("ajv");
  const { SceneUpdate } = require("@foxglove/schemas/jsonschema");
  const ajv = new Ajv({ allErrors: false, strict: false });
  validateScene = ajv.compile(SceneUpdate);
  result.validate = { official: 0, advertised: 0 };
}

function done(code) {
  fs.writeFileSync(opt.out, JSON.stringify(result));
  process.exit(code);
}
if (opt.duration > 0) {
  // --duration: listen this long, then end (a replay with --loop never finishes)
  setTimeout(() => { result.finished = true; done(0); }, opt.duration * 1000);
} else {
  setTimeout(() => { result.errors.push("timeout after " + opt.timeout + " s"); done(1); }, opt.timeout * 1000);
}

const ws = new WebSocket(opt.url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
const client = new FoxgloveClient({ ws });
const topicOf = {};  // subscription id -> topic
const decoder = new TextDecoder();

client.on("error", (e) => { result.errors.push(String(e && e.message ? e.message : e)); });
client.on("close", () => { if (!result.finished) result.errors.push("closed by the bridge"); done(result.finished ? 0 : 1); });
client.on("serverInfo", (info) => { result.server = info.name; result.capabilities = info.capabilities; });
client.on("status", (s) => { result.status_messages.push({ level: s.level, message: s.message }); });
client.on("advertise", (channels) => {
  for (const c of channels) {
    result.channels.push({ topic: c.topic, schemaName: c.schemaName, encoding: c.encoding });
    let schema;
    try { schema = JSON.parse(c.schema); } catch (e) { result.errors.push("schema of " + c.topic + " is not JSON"); continue; }
    if (opt.validate) {
      const Ajv = require("ajv");
      try { validateAdvertised[c.topic] = new Ajv({ strict: false }).compile(schema); }
      catch (e) { result.errors.push("schema of " + c.topic + " does not compile: " + e.message); }
    }
    topicOf[client.subscribe(c.id)] = c.topic;
  }
  if (opt.stall) {
    // a client that never reads again: the socket is paused for good
    ws._socket.pause();
  }
  if (opt.probe) {
    // both must be refused with a status message, not break the connection
    client.advertise({ topic: "/forged", encoding: "json", schemaName: "x" });
    ws.send(JSON.stringify({ op: "getParameters", parameterNames: [] }));
    ws.send("this is not json");
  }
});
client.on("message", ({ subscriptionId, timestamp, data }) => {
  const topic = topicOf[subscriptionId];
  const msg = JSON.parse(decoder.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength)));
  if (opt.validate && validateAdvertised[topic]) {
    if (!validateAdvertised[topic](msg)) result.invalid.push(topic + " vs advertised schema: " + JSON.stringify(validateAdvertised[topic].errors[0]));
    else result.validate.advertised += 1;
  }
  if (topic === "/scene") {
    if (opt.validate) {
      if (!validateScene(msg)) result.invalid.push("/scene vs foxglove.SceneUpdate: " + JSON.stringify(validateScene.errors[0]));
      else result.validate.official += 1;
    }
    let step = null;
    const cars = [];
    for (const e of msg.entities) {
      for (const m of e.metadata) if (m.key === "step") step = Number(m.value);
      const k = /^car(\d+)$/.exec(e.id);
      if (!k) continue;
      const c = e.cubes[0];
      const q = c.pose.orientation;
      cars[Number(k[1]) - 1] = { px: c.pose.position.x, py: c.pose.position.y,
                                 phi: 2 * Math.atan2(q.z, q.w), color: c.color };
    }
    const t = Number(timestamp) / 1e9;
    if (result.last_step !== null && step !== result.last_step + 1 && step !== 0) result.gaps += 1;
    result.last_step = step;
    result.scenes_total += 1;
    result.scene_count[step] = (result.scene_count[step] || 0) + 1;
    result.scenes[step] = { t: t, cars: cars };
  } else if (topic === "/episode") {
    result.statuses.push({ status: msg.status, step: msg.step, counters: [msg.deadline_misses, msg.fallbacks, msg.rejected_samples] });
    if ((msg.status === "finished" || msg.status === "aborted") && opt.duration <= 0) {
      result.finished = true;
      setTimeout(() => done(0), 300);
    }
  } else if (topic && topic.startsWith("/vehicles/")) {
    result.opinions[topic] = (result.opinions[topic] || 0) + 1;
  }
});
