#!/usr/bin/env node
// A headless Foxglove client of blf_bridge (docs/bridge.md), on Foxglove's own libraries:
// @foxglove/ws-protocol's FoxgloveClient over `ws`, and @foxglove/omgidl-serialization for the
// CDR payloads, decoded from the schema each channel advertises.
//
//   node bridge_check.mjs --url ws://127.0.0.1:PORT [--recording FILE.mcap] [--stall-s S]
//        [--timeout-s T] [--min-messages N] [--topics A,B]
//
// It connects (retrying until the bridge listens), subscribes to every channel and takes
// everything until the bridge closes the connection. --stall-s: it stops reading its socket for
// S seconds after subscribing (a slow client: the bridge must drop, not wait).
// Checks (each failure listed; exit 1 if any):
//   protocol  serverInfo, then an advertise of every DDS topic (encoding cdr, schemaEncoding
//             omgidl, schema name blf_msgs::<Type>) and of /blf/scene and /blf/live (json);
//   decode    every cdr message decodes with MessageReader from its channel's advertised schema;
//   time      in lockstep (capability "time") time frames never go back;
//   scene     /blf/scene is a foxglove.SceneUpdate with the vehicle, its path, the goal and
//             every obstacle's sphere;
//   recording with --recording: every streamed VehicleState payload is byte for byte the
//             recording's VehicleState message with the same log time (both simulated time).
// Prints one JSON summary line. Exit 0 all good, 1 a check failed, 2 bad usage.
import { readFile } from "node:fs/promises";

import wsProtocol from "@foxglove/ws-protocol";  // CommonJS: no named exports
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import WebSocket from "ws";

const { FoxgloveClient } = wsProtocol;
const args = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : dflt;
};
const url = opt("--url");
if (!url) {
  console.error("usage: node bridge_check.mjs --url ws://127.0.0.1:PORT [--recording FILE.mcap] " +
    "[--stall-s S] [--timeout-s T] [--min-messages N]");
  process.exit(2);
}
const recording = opt("--recording");
const stallS = Number(opt("--stall-s", "0"));
const timeoutS = Number(opt("--timeout-s", "120"));
const minMessages = Number(opt("--min-messages", "1"));
// --topics A,B: subscribe to these channels only (default: every channel), and check only them.
const only = opt("--topics") ? new Set(opt("--topics").split(",")) : null;
const errors = [];
const fail = (what) => { if (errors.length < 20) errors.push(what); };

// The session, as received.
const channels = new Map();  // id -> channel
const subs = new Map();      // subscription id -> channel
const perTopic = {};         // topic -> {count, bytes}
const streamedState = [];    // VehicleState: {timestamp, data}
let serverInfo = null, lastTime = -1n, timeFrames = 0, lastScene = null, lastLive = null;
const readers = new Map();   // channel id -> MessageReader

// Every handler is on before the socket opens: serverInfo and advertise come at once.
let ws = null, client = null;
function connect() {
  return new Promise((resolve) => {
    ws = new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
    client = new FoxgloveClient({ ws });
    client.on("error", () => {});  // a refused connection: retried below, or reported on close
    client.on("open", () => resolve(true));
    client.on("close", () => resolve(false));
    listen(client, ws);
  });
}

function listen(client, ws) {
  client.on("serverInfo", (info) => { serverInfo = info; });
  client.on("status", (s) => { if (s.level >= 1) fail(`status from the bridge: ${s.message}`); });
  client.on("advertise", (list) => {
    for (const ch of list) {
      channels.set(ch.id, ch);
      if (ch.encoding === "cdr") {
        try {
          readers.set(ch.id, new MessageReader(ch.schemaName, parseIDL(ch.schema)));
        } catch (e) {
          fail(`${ch.topic}: advertised schema does not parse: ${e.message}`);
        }
      }
      if (!only || only.has(ch.topic)) subs.set(client.subscribe(ch.id), ch);
    }
    if (stallS > 0) {  // a slow client: nothing read for a while
      ws._socket.pause();
      setTimeout(() => ws._socket.resume(), stallS * 1000);
    }
  });
  client.on("time", ({ timestamp }) => {
    if (timestamp < lastTime) fail(`time went back: ${lastTime} -> ${timestamp}`);
    lastTime = timestamp;
    ++timeFrames;
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const ch = subs.get(subscriptionId);
    if (!ch) { fail(`message for unknown subscription ${subscriptionId}`); return; }
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    const t = (perTopic[ch.topic] ??= { count: 0, bytes: 0 });
    ++t.count;
    t.bytes += bytes.length;
    if (ch.encoding === "cdr") {
      const r = readers.get(ch.id);
      try {
        if (r) r.readMessage(bytes);
      } catch (e) {
        fail(`${ch.topic}: payload does not decode: ${e.message}`);
      }
      if (ch.topic === "VehicleState") streamedState.push({ timestamp, data: bytes.slice() });
    } else {
      const j = JSON.parse(new TextDecoder().decode(bytes));
      if (ch.topic === "/blf/scene") lastScene = j;
      if (ch.topic === "/blf/live") lastLive = j;
    }
  });
}

const deadline = Date.now() + timeoutS * 1000;
let open = false;
while (!open && Date.now() < deadline) {
  open = await connect();
  if (!open) await new Promise((r) => setTimeout(r, 100));
}
if (!open) {
  console.log(JSON.stringify({ errors: [`could not connect to ${url} in ${timeoutS} s`] }));
  process.exit(1);
}


const closed = await new Promise((resolve) => {
  const timer = setTimeout(() => resolve(false), Math.max(0, deadline - Date.now()));
  client.on("close", () => { clearTimeout(timer); resolve(true); });
});
if (!closed) {
  fail(`the bridge did not close the connection within ${timeoutS} s`);
  ws.terminate();
}

// protocol
if (!serverInfo) fail("no serverInfo");
const byTopic = new Map([...channels.values()].map((c) => [c.topic, c]));
for (const [topic, c] of byTopic) {
  if (topic.startsWith("/blf/")) continue;
  if (c.encoding !== "cdr" || c.schemaEncoding !== "omgidl" || c.schemaName !== `blf_msgs::${topic}`) {
    fail(`${topic}: advertised as ${c.encoding}/${c.schemaEncoding}/${c.schemaName}`);
  }
}
for (const [topic, schema] of [["/blf/scene", "foxglove.SceneUpdate"], ["/blf/live", "blf.LiveView"]]) {
  const c = byTopic.get(topic);
  if (!c || c.encoding !== "json" || c.schemaName !== schema) fail(`${topic} not advertised as json ${schema}`);
}
if (!byTopic.has("VehicleState")) fail("VehicleState not advertised");
const lockstep = serverInfo?.capabilities?.includes("time");
if (lockstep && timeFrames === 0) fail("lockstep (capability time) but no time frame");
if ((perTopic.VehicleState?.count ?? 0) < minMessages) {
  fail(`only ${perTopic.VehicleState?.count ?? 0} VehicleState messages (want >= ${minMessages})`);
}

// scene
if (only && !only.has("/blf/scene")) {
  // not asked for
} else if (!lastScene) {
  fail("no /blf/scene message");
} else {
  const ids = new Set(lastScene.entities.map((e) => e.id));
  for (const id of ["vehicle", "path", "goal"]) if (!ids.has(id)) fail(`scene lacks entity ${id}`);
  const obstacles = lastScene.entities.filter((e) => e.id.startsWith("obstacle_"));
  if (obstacles.length === 0 || obstacles.some((e) => e.spheres.length !== 1)) {
    fail("scene: each obstacle needs one sphere");
  }
  if (lastLive && obstacles.length !== lastLive.obstacles.length) {
    fail(`scene has ${obstacles.length} obstacles, live ${lastLive.obstacles.length}`);
  }
}

// recording
let compared = 0;
if (recording) {
  // The recorder closes its file (summary, then the magic) after the flight, as the bridge does:
  // wait for the closing magic.
  const MAGIC = Buffer.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]);
  let buf = Buffer.alloc(0);
  for (const until = Date.now() + 20000; Date.now() < until;) {
    buf = await readFile(recording).catch(() => Buffer.alloc(0));
    if (buf.length > 16 && buf.subarray(buf.length - 8).equals(MAGIC)) break;
    await new Promise((r) => setTimeout(r, 100));
  }
  const reader = await McapIndexedReader.Initialize({
    readable: {
      size: async () => BigInt(buf.length),
      read: async (offset, length) => buf.subarray(Number(offset), Number(offset + length)),
    },
    decompressHandlers: await loadDecompressHandlers(),
  });
  const recorded = new Map();  // log time -> payload
  for await (const m of reader.readMessages({ topics: ["VehicleState"] })) {
    recorded.set(m.logTime, m.data);
  }
  for (const s of streamedState) {
    const r = recorded.get(s.timestamp);
    if (!r) {
      fail(`VehicleState at ${s.timestamp} ns streamed but not recorded`);
    } else if (Buffer.compare(Buffer.from(r), Buffer.from(s.data)) !== 0) {
      fail(`VehicleState at ${s.timestamp} ns: streamed payload differs from the recording`);
    } else {
      ++compared;
    }
  }
}

console.log(JSON.stringify({
  lockstep, time_frames: timeFrames, last_time_ns: String(lastTime), topics: perTopic,
  channels: channels.size, compared_with_recording: compared,
  live: lastLive, errors,
}));
process.exit(errors.length ? 1 : 0);
