#!/usr/bin/env node
// Independent check of a blfnav recording with the readers Foxglove itself uses: @mcap/core
// (McapIndexedReader and McapStreamReader), @mcap/support (zstd/lz4 decompression),
// @foxglove/omgidl-parser and @foxglove/omgidl-serialization (CDR decoding from the IDL text
// stored in the file). Nothing here shares code with the C++ writer, reader or blf_rec.
//
//   node check_recording.mjs FILE.mcap --expect-counts METRICS.json
//        [--plant-trajectory trajectory.csv] [--idl blf_msgs.idl]
//        [--expect-compression zstd|lz4|none|any] [--allow-seq-gaps]
//
// Checks (each failure is listed; exit 1 if any):
//   file     magic in the first and last 8 bytes; summary, statistics, chunk indexes and summary
//            offsets present; chunk, summary and data-section CRCs present and correct (the data
//            section CRC is recomputed here: @mcap/core does not check it); every chunk compressed
//            as expected; readMessages({validateCrcs: true}) and a McapStreamReader pass over the
//            whole file read the same messages, schemas and channels.
//   topics   exactly the 9 topics, one channel each, message encoding "cdr", QoS metadata
//            (reliability, history, durability) with valid values; one omgidl schema per type
//            named "blf_msgs::<Type>" whose text is idl/blf_msgs.idl.
//   counts   per channel: messages read == Statistics.channelMessageCounts == the recorder's own
//            count (METRICS.json services.recorder.topics.<topic>.recorded), message sequence
//            numbers 1..N; Statistics message/schema/channel/chunk counts and time range.
//   decode   every message of every channel with MessageReader (root = the schema name) and, to
//            catch a decode that "succeeds" on the wrong layout, re-encoded with MessageWriter in
//            the same encapsulation: the bytes must equal the payload (up to 3 bytes of padding).
//   seq      the writers' own counters, decoded: stamp.writer_seq per topic and vehicle_id starts
//            at 0 and has no hole (--allow-seq-gaps: report only, e.g. for a recording started
//            mid-run or real-time best-effort topics) and no duplicate (a second system on the
//            same DDS domain shows up here); reordering is reported, not failed.
//   plant    with --plant-trajectory: every trajectory.csv row (t_s = sim_step / 1000) has a
//            VehicleState with that stamp.sim_step whose position_m and euler_rad equal the
//            row's px/py/pz_m and roll/pitch/yaw_rad exactly (17 significant digits); >= 100 rows.
// Prints a JSON summary on stdout. Exit 0 all good, 1 a check failed, 2 bad usage or unreadable input.
import { createReadStream } from "node:fs";
import { open, readFile } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader, MessageWriter } from "@foxglove/omgidl-serialization";

const HERE = path.dirname(fileURLToPath(import.meta.url));
const TOPICS = ["VehicleState", "SensorReadings", "StateEstimate", "ObstacleTruth", "ObstacleTrack",
  "NavigationGoal", "AttitudeSetpoint", "ThrustTorque", "RotorCommand", "ControllerDiagnostics",
  "BarrierClearance", "ServiceStatus"];
// Written only by a monitor node (idl/blf_msgs.idl, writer=*), or only when the state estimator
// flies (docs/estimation.md): empty in a paper-mode flight.
const MONITOR_TOPICS = new Set(["BarrierClearance", "SensorReadings", "StateEstimate"]);
// docs/qos.md: state topics are transient-local in both modes, streams volatile.
const TRANSIENT_LOCAL = new Set(["NavigationGoal", "ServiceStatus"]);
const QOS_KEYS = ["reliability", "history", "durability"];
const MAGIC = Uint8Array.from([0x89, 0x4d, 0x43, 0x41, 0x50, 0x30, 0x0d, 0x0a]); // \x89MCAP0\r\n
const MAX_ERRORS_PER_KIND = 5;

const USAGE = "usage: node check_recording.mjs FILE.mcap --expect-counts METRICS.json " +
  "[--plant-trajectory trajectory.csv] [--idl blf_msgs.idl] [--expect-compression zstd|lz4|none|any] " +
  "[--allow-seq-gaps]";

class UsageError extends Error {}

function parseArgs(argv) {
  const a = { file: undefined, counts: undefined, trajectory: undefined, idl: undefined,
    compression: "zstd", allowSeqGaps: false };
  const flags = { "--expect-counts": "counts", "--plant-trajectory": "trajectory", "--idl": "idl",
    "--expect-compression": "compression" };
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    if (arg === "--allow-seq-gaps") {
      a.allowSeqGaps = true;
      continue;
    }
    if (arg === "-h" || arg === "--help") {
      console.log(USAGE);
      process.exit(0);
    }
    const [flag, inline] = arg.startsWith("--") ? arg.split(/=(.*)/s, 2) : [arg, undefined];
    if (flag in flags) {
      const v = inline ?? argv[++i];
      if (v === undefined) throw new UsageError(`${flag} needs a value`);
      a[flags[flag]] = v;
    } else if (arg.startsWith("--")) {
      throw new UsageError(`unknown option ${arg}`);
    } else if (a.file === undefined) {
      a.file = arg;
    } else {
      throw new UsageError(`unexpected argument ${arg}`);
    }
  }
  if (a.file === undefined) throw new UsageError("no MCAP file given");
  if (a.counts === undefined) throw new UsageError("--expect-counts METRICS.json is required");
  if (!["zstd", "none", "any", "lz4"].includes(a.compression)) {
    throw new UsageError(`--expect-compression: '${a.compression}' is not zstd, lz4, none or any`);
  }
  return a;
}

// ---- small helpers -----------------------------------------------------------------------------

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; ++n) {
    let c = n;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();
function crc32Update(crc, bytes) {
  for (let i = 0; i < bytes.length; ++i) crc = CRC_TABLE[(crc ^ bytes[i]) & 0xff] ^ (crc >>> 8);
  return crc;
}

const equalBytes = (a, b) => a.length === b.length && a.every((v, i) => v === b[i]);
const hex = (bytes) => Buffer.from(bytes).toString("hex");

// JSON with BigInt and typed arrays.
function toJson(value) {
  return JSON.stringify(value, (_k, v) => {
    if (typeof v === "bigint") return v <= BigInt(Number.MAX_SAFE_INTEGER) ? Number(v) : v.toString();
    if (ArrayBuffer.isView(v)) return Array.from(v, (x) => (typeof x === "bigint" ? Number(x) : x));
    if (v instanceof Map) return Object.fromEntries(v);
    return v;
  }, 2);
}

class Failures {
  constructor() { this.list = []; this.perKind = new Map(); this.suppressed = 0; }
  add(kind, msg) {
    const n = (this.perKind.get(kind) ?? 0) + 1;
    this.perKind.set(kind, n);
    if (n <= MAX_ERRORS_PER_KIND) this.list.push(`${kind}: ${msg}`);
    else ++this.suppressed;
  }
  check(cond, kind, msg) { if (!cond) this.add(kind, typeof msg === "function" ? msg() : msg); return cond; }
  get ok() { return this.list.length === 0; }
}

// A seekable IReadable over a file, for McapIndexedReader.
async function fileReadable(file) {
  const fh = await open(file, "r");
  const size = BigInt((await fh.stat()).size);
  return {
    fh,
    size: async () => size,
    read: async (offset, length) => {
      if (offset + length > size) throw new Error(`read past the end: ${offset}+${length} > ${size}`);
      const buf = new Uint8Array(Number(length));
      let done = 0;
      while (done < buf.length) {
        const { bytesRead } = await fh.read(buf, done, buf.length - done, Number(offset) + done);
        if (bytesRead === 0) throw new Error(`short read at ${Number(offset) + done}`);
        done += bytesRead;
      }
      return buf;
    },
  };
}

// The recorder's counts: services.recorder.topics.<topic>.recorded.
async function expectedCounts(metricsFile) {
  let m;
  try {
    m = JSON.parse(await readFile(metricsFile, "utf8"));
  } catch (e) {
    throw new UsageError(`--expect-counts ${metricsFile}: ${e.message}`);
  }
  const topics = m?.services?.recorder?.topics;
  if (topics === undefined || typeof topics !== "object") {
    throw new UsageError(`--expect-counts ${metricsFile}: no services.recorder.topics (was the run recorded?)`);
  }
  return { topics, simSteps: m.sim_steps };
}

// trajectory.csv: rows keyed by sim_step = t_s * 1000.
async function plantRows(csvFile) {
  let text;
  try {
    text = await readFile(csvFile, "utf8");
  } catch (e) {
    throw new UsageError(`--plant-trajectory ${csvFile}: ${e.message}`);
  }
  const lines = text.split(/\r?\n/).filter((l) => l.length > 0);
  const header = lines.shift()?.split(",") ?? [];
  const cols = ["t_s", "px_m", "py_m", "pz_m", "roll_rad", "pitch_rad", "yaw_rad"];
  const idx = Object.fromEntries(cols.map((c) => [c, header.indexOf(c)]));
  const missing = cols.filter((c) => idx[c] < 0);
  if (missing.length) throw new UsageError(`--plant-trajectory ${csvFile}: no column ${missing.join(", ")}`);
  const rows = new Map();
  const bad = [];
  for (const [n, line] of lines.entries()) {
    const cells = line.split(",");
    const t = Number(cells[idx.t_s]);
    const step = Math.round(t * 1000);
    if (!Number.isFinite(t) || Math.abs(t * 1000 - step) > 1e-6 || step < 0) {
      bad.push(`line ${n + 2}: t_s '${cells[idx.t_s]}' is not a whole millisecond`);
      continue;
    }
    rows.set(BigInt(step), {
      line: n + 2,
      position: ["px_m", "py_m", "pz_m"].map((c) => ({ text: cells[idx[c]], v: Number(cells[idx[c]]) })),
      euler: ["roll_rad", "pitch_rad", "yaw_rad"].map((c) => ({ text: cells[idx[c]], v: Number(cells[idx[c]]) })),
    });
  }
  return { rows, bad };
}

// ---- the checks --------------------------------------------------------------------------------

async function checkFileFrame(readable, f, summary) {
  const size = await readable.size();
  summary.bytes = Number(size);
  if (size < 16n) {
    f.add("file", `${size} bytes: too short to be an MCAP file`);
    return false;
  }
  const head = await readable.read(0n, 8n);
  const tail = await readable.read(size - 8n, 8n);
  f.check(equalBytes(head, MAGIC), "file", () => `leading magic is ${hex(head)}, expected ${hex(MAGIC)}`);
  f.check(equalBytes(tail, MAGIC), "file", () => `trailing magic is ${hex(tail)}, expected ${hex(MAGIC)} (truncated? try blf_rec recover)`);
  return equalBytes(head, MAGIC) && equalBytes(tail, MAGIC);
}

async function dataSectionCrc(file, end) {
  let crc = 0xffffffff;
  let seen = 0;
  if (end > 0) {
    for await (const piece of createReadStream(file, { start: 0, end: end - 1, highWaterMark: 1 << 20 })) {
      crc = crc32Update(crc, piece);
      seen += piece.length;
    }
  }
  if (seen !== end) throw new Error(`read ${seen} of ${end} data-section bytes`);
  return (crc ^ 0xffffffff) >>> 0;
}

function checkIndexedStructure(reader, f, summary, opts) {
  const { footer, statistics } = reader;
  summary.header = { profile: reader.header.profile, library: reader.header.library };
  f.check(footer.summaryStart !== 0n, "summary", "footer.summary_start is 0: no summary section");
  f.check(footer.summaryOffsetStart !== 0n, "summary", "footer.summary_offset_start is 0: no summary offsets");
  f.check(footer.summaryCrc !== 0, "summary", "footer.summary_crc is 0: summary CRC not written");
  f.check(statistics !== undefined, "summary", "no Statistics record in the summary");
  f.check(reader.chunkIndexes.length > 0, "summary", "no ChunkIndex records in the summary");
  f.check(reader.summaryOffsetsByOpcode.size > 0, "summary", "no SummaryOffset records");
  f.check(reader.dataSectionCrc !== undefined, "crc", "DataEnd.data_section_crc is 0: not written");
  const compressions = new Map();
  for (const ci of reader.chunkIndexes) {
    const c = ci.compression === "" ? "none" : ci.compression;
    compressions.set(c, (compressions.get(c) ?? 0) + 1);
    if (opts.compression !== "any") {
      f.check(c === opts.compression, "chunks", `chunk at ${ci.chunkStartOffset} is '${c}', expected '${opts.compression}'`);
    }
    f.check(ci.messageIndexOffsets.size > 0, "chunks", `chunk at ${ci.chunkStartOffset} has no message indexes`);
  }
  summary.chunks = { count: reader.chunkIndexes.length, compression: Object.fromEntries(compressions) };
}

function checkSchemasAndChannels(schemas, channels, f, summary, idlText) {
  const byTopic = new Map();
  for (const ch of channels.values()) {
    if (!f.check(!byTopic.has(ch.topic), "channels", `topic ${ch.topic} has more than one channel`)) continue;
    byTopic.set(ch.topic, ch);
  }
  const topics = [...byTopic.keys()];
  for (const t of TOPICS) f.check(byTopic.has(t), "channels", `no channel for topic ${t}`);
  for (const t of topics) f.check(TOPICS.includes(t), "channels", `unexpected topic ${t}`);
  const names = new Map();
  for (const s of schemas.values()) {
    f.check(!names.has(s.name), "schemas", `schema ${s.name} is stored more than once (ids ${names.get(s.name)} and ${s.id})`);
    names.set(s.name, s.id);
    f.check(s.encoding === "omgidl", "schemas", `schema ${s.name}: encoding '${s.encoding}', expected 'omgidl'`);
    if (idlText !== undefined) {
      const text = new TextDecoder().decode(s.data);
      f.check(text === idlText, "schemas", `schema ${s.name}: text differs from idl/blf_msgs.idl (${text.length} vs ${idlText.length} chars)`);
    }
  }
  f.check(schemas.size === TOPICS.length, "schemas", `${schemas.size} schemas, expected ${TOPICS.length} (one per type)`);
  for (const [topic, ch] of byTopic) {
    const schema = schemas.get(ch.schemaId);
    const want = `blf_msgs::${topic}`;
    f.check(schema !== undefined, "channels", `${topic}: schema id ${ch.schemaId} not in the file`);
    f.check(schema?.name === want, "channels", `${topic}: schema '${schema?.name}', expected '${want}'`);
    f.check(ch.messageEncoding === "cdr", "channels", `${topic}: message encoding '${ch.messageEncoding}', expected 'cdr'`);
    const md = ch.metadata;
    for (const k of QOS_KEYS) f.check(md.has(k), "qos", `${topic}: metadata has no '${k}'`);
    if (md.has("reliability")) {
      f.check(["reliable", "best_effort"].includes(md.get("reliability")), "qos", `${topic}: reliability '${md.get("reliability")}'`);
    }
    if (md.has("history")) {
      f.check(/^keep_(last [1-9][0-9]*|all)$/.test(md.get("history")), "qos", `${topic}: history '${md.get("history")}'`);
    }
    if (md.has("durability")) {
      const want = TRANSIENT_LOCAL.has(topic) ? "transient_local" : "volatile";
      f.check(md.get("durability") === want, "qos", `${topic}: durability '${md.get("durability")}', expected '${want}' (docs/qos.md)`);
    }
    summary.topics[topic] = { channel_id: ch.id, schema: schema?.name, qos: Object.fromEntries(md) };
  }
  return byTopic;
}

// Decoders per schema id: MessageReader for the root named like the schema, MessageWriter to
// re-encode; a parse failure is reported once per schema.
function makeDecoders(schemas, f, summary) {
  const decoders = new Map();
  for (const s of schemas.values()) {
    if (s.encoding !== "omgidl") continue;
    try {
      const defs = parseIDL(new TextDecoder().decode(s.data));
      summary.idl ??= {
        definitions: defs.length,
        key_fields: defs.flatMap((d) => (d.definitions ?? []).filter((x) => x.annotations?.key)
          .map((x) => `${d.name}.${x.name}`)),
        extensibility: [...new Set(defs.map((d) => Object.keys(d.annotations ?? {})
          .find((k) => ["final", "appendable", "mutable"].includes(k)) ?? "none (read as final)"))],
      };
      const reader = new MessageReader(s.name, defs);
      const writers = new Map(); // encapsulation kind -> MessageWriter
      decoders.set(s.id, {
        read: (data) => reader.readMessage(data),
        reencode: (msg, kind) => {
          if (!writers.has(kind)) writers.set(kind, new MessageWriter(s.name, defs, { kind }));
          return writers.get(kind).writeMessage(msg);
        },
      });
    } catch (e) {
      f.add("decode", `schema ${s.name}: omgidl-parser/MessageReader cannot use it: ${e.message}`);
    }
  }
  return decoders;
}

function checkPayload(topic, m, dec, f, stats) {
  const data = m.data;
  if (!f.check(data.length >= 4, "decode", `${topic} seq ${m.sequence}: ${data.length}-byte payload, no CDR header`)) return undefined;
  const kind = data[1];
  stats.encapsulation.add(`0x${data[0].toString(16).padStart(2, "0")}${kind.toString(16).padStart(2, "0")}`);
  let msg;
  try {
    msg = dec.read(data);
  } catch (e) {
    f.add("decode", `${topic} seq ${m.sequence} (log time ${m.logTime}): ${e.message}`);
    return undefined;
  }
  try {
    const again = dec.reencode(msg, kind);
    // Same bytes after the 2 encapsulation-options bytes; the payload may carry up to 3 bytes
    // of trailing alignment padding that CdrWriter does not write.
    const extra = data.length - again.length;
    const same = extra >= 0 && extra <= 3 && again[0] === data[0] && again[1] === data[1] &&
      again.subarray(4).every((v, i) => v === data[4 + i]);
    if (!same) {
      f.add("decode", `${topic} seq ${m.sequence}: re-encoding the decoded message gives ${again.length} bytes that differ from the ${data.length}-byte payload (trailing bytes or another layout)`);
      return undefined;
    }
  } catch (e) {
    f.add("decode", `${topic} seq ${m.sequence}: re-encoding failed: ${e.message}`);
    return undefined;
  }
  ++stats.decoded;
  return msg;
}

async function streamPass(file, handlers, perChannel, f) {
  const reader = new McapStreamReader({ decompressHandlers: handlers, validateCrcs: true });
  const counts = new Map();
  const schemas = new Map();
  const channels = new Map();
  let statistics;
  let records = 0;
  try {
    for await (const piece of createReadStream(file, { highWaterMark: 1 << 20 })) {
      reader.append(piece);
      for (let r; (r = reader.nextRecord());) {
        ++records;
        if (r.type === "Message") {
          counts.set(r.channelId, (counts.get(r.channelId) ?? 0) + 1);
          // Sequence numbers in the order written: 1..N per channel (the recorder numbers
          // each channel's messages from 1).
          const st = perChannel.get(r.channelId);
          if (st !== undefined && r.sequence !== st.nextSeq) {
            if (st.seqErrors++ === 0) f.add("sequence", `channel ${r.channelId}: sequence ${r.sequence}, expected ${st.nextSeq}`);
          }
          if (st !== undefined) st.nextSeq = r.sequence + 1;
        }
        else if (r.type === "Schema") schemas.set(r.id, r);
        else if (r.type === "Channel") channels.set(r.id, r);
        else if (r.type === "Statistics") statistics = r;
      }
    }
  } catch (e) {
    f.add("stream", `McapStreamReader: ${e.message}`);
    return undefined;
  }
  f.check(reader.done(), "stream", `McapStreamReader did not reach a valid footer (${reader.bytesRemaining()} bytes left unparsed)`);
  return { counts, schemas, channels, statistics, records };
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const f = new Failures();
  const summary = { file: path.resolve(opts.file), ok: false, bytes: null, header: null,
    chunks: null, messages: null, span_s: null, idl_text_compared_with: null, idl: null,
    topics: {} };
  const expected = await expectedCounts(opts.counts);
  const idlPath = opts.idl ?? path.join(HERE, "..", "..", "idl", "blf_msgs.idl");
  let idlText;
  try {
    idlText = await readFile(idlPath, "utf8");
  } catch (e) {
    if (opts.idl !== undefined) throw new UsageError(`--idl ${opts.idl}: ${e.message}`);
  }
  summary.idl_text_compared_with = idlText === undefined ? null : path.resolve(idlPath);
  const plant = opts.trajectory ? await plantRows(opts.trajectory) : undefined;

  let readable;
  try {
    readable = await fileReadable(opts.file);
  } catch (e) {
    throw new UsageError(`${opts.file}: ${e.message}`);
  }
  const handlers = await loadDecompressHandlers();
  try {
    const framed = await checkFileFrame(readable, f, summary);
    let reader;
    if (framed) {
      try {
        reader = await McapIndexedReader.Initialize({ readable, decompressHandlers: handlers });
      } catch (e) {
        f.add("summary", `McapIndexedReader.Initialize: ${e.message}`);
      }
    }
    if (reader !== undefined) {
      checkIndexedStructure(reader, f, summary, opts);
      if (reader.dataSectionCrc !== undefined) {
        const crc = await dataSectionCrc(opts.file, Number(reader.dataEndOffset));
        f.check(crc === reader.dataSectionCrc, "crc", `data section CRC is ${crc}, DataEnd says ${reader.dataSectionCrc}`);
      }
      for (const ci of reader.chunkIndexes) {
        // Chunk CRCs are what readMessages validates; a 0 would silently skip that.
        const rec = await readable.read(ci.chunkStartOffset + 9n + 16n, 12n); // after start/end time
        const crc = new DataView(rec.buffer, rec.byteOffset).getUint32(8, true);
        f.check(crc !== 0, "crc", `chunk at ${ci.chunkStartOffset}: uncompressed_crc is 0 (not written)`);
      }
      const byTopic = checkSchemasAndChannels(reader.schemasById, reader.channelsById, f, summary, idlText);
      const decoders = makeDecoders(reader.schemasById, f, summary);

      // Every message, CRC-checked, decoded and re-encoded.
      const perChannel = new Map();
      for (const id of reader.channelsById.keys()) {
        perChannel.set(id, { read: 0, decoded: 0, encapsulation: new Set(), nextSeq: 1, seqErrors: 0,
          writers: new Map() });
      }
      let total = 0;
      let minLog, maxLog;
      const plantSeen = new Set();
      const plantCheck = { compared: 0, mismatches: 0, states_without_row: 0 };
      try {
        for await (const m of reader.readMessages({ validateCrcs: true })) {
          ++total;
          minLog = minLog === undefined || m.logTime < minLog ? m.logTime : minLog;
          maxLog = maxLog === undefined || m.logTime > maxLog ? m.logTime : maxLog;
          const ch = reader.channelsById.get(m.channelId);
          const st = perChannel.get(m.channelId);
          if (!f.check(ch !== undefined, "messages", `message on unknown channel ${m.channelId}`)) continue;
          ++st.read;
          const dec = decoders.get(ch.schemaId);
          if (dec === undefined) continue;
          const msg = checkPayload(ch.topic, m, dec, f, st);
          if (msg?.stamp?.writer_seq !== undefined) {
            const key = msg.vehicle_id ?? 0;
            let w = st.writers.get(key);
            if (w === undefined) st.writers.set(key, (w = { seqs: new Set(), n: 0, back: 0, prev: -1n }));
            const seq = msg.stamp.writer_seq;
            ++w.n;
            if (seq < w.prev) ++w.back;
            w.prev = seq;
            w.seqs.add(seq);
          }
          if (msg !== undefined && plant !== undefined && ch.topic === "VehicleState") {
            const step = msg.stamp.sim_step;
            if (step % 10n === 0n) {
              const row = plant.rows.get(step);
              if (row === undefined) {
                ++plantCheck.states_without_row;
              } else {
                plantSeen.add(step);
                ++plantCheck.compared;
                const pairs = [["position_m", msg.position_m, row.position], ["euler_rad", msg.euler_rad, row.euler]];
                for (const [name, got, want] of pairs) {
                  for (let i = 0; i < 3; ++i) {
                    if (got[i] !== want[i].v) {
                      ++plantCheck.mismatches;
                      f.add("plant", `sim_step ${step} ${name}[${i}] = ${got[i]} in the recording, ${want[i].text} in trajectory.csv line ${row.line}`);
                    }
                  }
                }
              }
            }
          }
        }
      } catch (e) {
        f.add("messages", `readMessages({validateCrcs: true}) stopped after ${total} messages: ${e.message}`);
      }
      const stats = reader.statistics;
      if (stats !== undefined) {
        f.check(stats.messageCount === BigInt(total), "counts", `Statistics.message_count ${stats.messageCount}, read ${total}`);
        f.check(stats.schemaCount === reader.schemasById.size, "counts", `Statistics.schema_count ${stats.schemaCount}, ${reader.schemasById.size} schemas`);
        f.check(stats.channelCount === reader.channelsById.size, "counts", `Statistics.channel_count ${stats.channelCount}, ${reader.channelsById.size} channels`);
        f.check(stats.chunkCount === reader.chunkIndexes.length, "counts", `Statistics.chunk_count ${stats.chunkCount}, ${reader.chunkIndexes.length} chunk indexes`);
        if (total > 0) {
          f.check(stats.messageStartTime === minLog && stats.messageEndTime === maxLog, "counts",
            `Statistics time range [${stats.messageStartTime}, ${stats.messageEndTime}], messages span [${minLog}, ${maxLog}]`);
        }
      }
      summary.messages = total;
      summary.span_s = total > 0 ? Number(maxLog - minLog) * 1e-9 : 0;

      // The same file, front to back, with the stream reader.
      const stream = await streamPass(opts.file, handlers, perChannel, f);
      if (stream !== undefined) {
        f.check(stream.schemas.size === reader.schemasById.size && stream.channels.size === reader.channelsById.size,
          "stream", `stream reader saw ${stream.schemas.size} schemas / ${stream.channels.size} channels, summary has ${reader.schemasById.size} / ${reader.channelsById.size}`);
        for (const [id, ch] of stream.channels) {
          const s = reader.channelsById.get(id);
          f.check(s !== undefined && s.topic === ch.topic && s.schemaId === ch.schemaId, "stream", `channel ${id} (${ch.topic}) differs between the data section and the summary`);
        }
      }
      for (const [topic, ch] of byTopic) {
        const st = perChannel.get(ch.id);
        const t = summary.topics[topic];
        const inStats = stats?.channelMessageCounts.get(ch.id);
        const rec = expected.topics[topic];
        t.messages = st.read;
        t.decoded = st.decoded;
        t.statistics = inStats === undefined ? null : Number(inStats);
        t.stream_reader = stream?.counts.get(ch.id) ?? 0;
        t.recorder_recorded = rec?.recorded ?? null;
        t.recorder_received = rec?.received ?? null;
        t.encapsulation = [...st.encapsulation];
        f.check(st.read > 0 || MONITOR_TOPICS.has(topic), "counts", `${topic}: no messages`);
        f.check(inStats !== undefined && inStats === BigInt(st.read), "counts", `${topic}: read ${st.read}, Statistics says ${inStats}`);
        if (stream !== undefined) f.check(t.stream_reader === st.read, "counts", `${topic}: indexed reader read ${st.read}, stream reader ${t.stream_reader}`);
        f.check(rec !== undefined, "counts", `${topic}: not in the recorder's counts (${opts.counts})`);
        if (rec !== undefined) f.check(rec.recorded === st.read, "counts", `${topic}: read ${st.read}, the recorder says it recorded ${rec.recorded}`);
        f.check(st.decoded === st.read, "decode", `${topic}: ${st.read - st.decoded} of ${st.read} messages did not decode`);
        f.check(st.seqErrors === 0, "sequence", `${topic}: ${st.seqErrors} messages out of sequence 1..N`);
        if (st.writers.size > 0) {
          t.writer_seq = {};
          for (const [key, w] of st.writers) {
            const sorted = [...w.seqs].sort((x, y) => (x < y ? -1 : x > y ? 1 : 0));
            const first = sorted[0], last = sorted.at(-1);
            const holes = [];
            for (let i = 1; i < sorted.length && holes.length < 3; ++i) {
              if (sorted[i] !== sorted[i - 1] + 1n) holes.push(`${sorted[i - 1] + 1n}..${sorted[i] - 1n}`);
            }
            const missing = Number(last - first + 1n) - sorted.length;
            const duplicates = w.n - sorted.length;
            t.writer_seq[`vehicle_id ${key}`] = { first, last, missing, duplicates, out_of_order: w.back };
            if (!opts.allowSeqGaps) {
              f.check(first === 0n, "seq", `${topic} vehicle_id ${key}: writer_seq starts at ${first}, not 0: the start of the stream is not in the recording`);
              f.check(missing === 0, "seq", `${topic} vehicle_id ${key}: ${missing} samples missing from writer_seq ${first}..${last} (first holes: ${holes.join(", ")})`);
            }
            f.check(duplicates === 0, "seq", `${topic} vehicle_id ${key}: ${duplicates} duplicate writer_seq values`);
          }
        }
      }
      for (const topic of Object.keys(expected.topics)) {
        f.check(byTopic.has(topic), "counts", `the recorder counted topic ${topic} that has no channel in the file`);
      }

      if (plant !== undefined) {
        for (const b of plant.bad) f.add("plant", b);
        const lastStep = BigInt(expected.simSteps ?? Number.MAX_SAFE_INTEGER);
        const unmatched = [...plant.rows.keys()].filter((s) => !plantSeen.has(s) && s < lastStep);
        f.check(unmatched.length === 0, "plant", `${unmatched.length} trajectory.csv rows have no VehicleState in the recording (first: sim_step ${unmatched[0]})`);
        f.check(plantCheck.compared >= 100, "plant", `only ${plantCheck.compared} VehicleState messages compared with trajectory.csv, need >= 100`);
        summary.plant_trajectory = { file: path.resolve(opts.trajectory), csv_rows: plant.rows.size, ...plantCheck };
      }
    }
  } finally {
    await readable.fh.close();
  }
  summary.ok = f.ok;
  summary.failures = f.list;
  if (f.suppressed) summary.failures_suppressed = f.suppressed;
  console.log(toJson(summary));
  if (!f.ok) {
    console.error(`check_recording: FAIL: ${opts.file}: ${f.list.length + f.suppressed} problem(s); first: ${f.list[0]}`);
    return 1;
  }
  console.error(`check_recording: OK: ${opts.file}: ${summary.messages} messages on ${Object.keys(summary.topics).length} topics`);
  return 0;
}

main().then((rc) => process.exit(rc), (e) => {
  if (e instanceof UsageError) {
    console.error(`check_recording: ${e.message}\n${USAGE}`);
    process.exit(2);
  }
  console.error(`check_recording: FAIL: ${e.stack ?? e}`);
  process.exit(1);
});
