#!/usr/bin/env node
// Independent check of `blf_rec export-ros2` (docs/recording.md, "ROS 2") with the readers ROS
// tools on the web use: @mcap/core, @foxglove/rosmsg (ros2msg definitions) and
// @foxglove/rosmsg2-serialization (CDR as a ROS 2 middleware writes it). Nothing here shares code
// with the C++ exporter.
//
//   node ros2_check.mjs EXPORT.mcap --trajectory trajectory.csv --metrics metrics.json
//
// Checks (each failure listed; exit 1 if any):
//   file     profile "ros2"; channels /blf/odom, /blf/pose, /blf/obstacles with message encoding
//            cdr and ros2msg schemas nav_msgs/msg/Odometry, geometry_msgs/msg/PoseStamped,
//            visualization_msgs/msg/MarkerArray that parse as ROS 2 definitions;
//   decode   every message decodes, and its header stamp equals its log time;
//   odom     every trajectory.csv row (t_s) has an Odometry and a PoseStamped at that stamp
//            whose position equals px/py/pz_m exactly, whose orientation is the quaternion of
//            roll/pitch/yaw_rad (R = Rz Ry Rx, computed here) within 1e-12, and whose twist is
//            the world velocity in the body frame (R^T v) and the body rates, within 1e-9;
//   markers  one SPHERE per ObstacleTruth, scale 2 R_i with R_i from metrics.json's obstacles.
// Prints a JSON summary line. Exit 0 all good, 1 a check failed, 2 bad usage.
import { readFile } from "node:fs/promises";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";
import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";

const args = process.argv.slice(2);
const opt = (name) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : undefined;
};
const file = args[0], trajectory = opt("--trajectory"), metricsFile = opt("--metrics");
if (!file || file.startsWith("--") || !trajectory || !metricsFile) {
  console.error("usage: node ros2_check.mjs EXPORT.mcap --trajectory trajectory.csv --metrics metrics.json");
  process.exit(2);
}
const errors = [];
const fail = (what) => { if (errors.length < 20) errors.push(what); };

const buf = await readFile(file);
const reader = await McapIndexedReader.Initialize({
  readable: {
    size: async () => BigInt(buf.length),
    read: async (offset, length) => buf.subarray(Number(offset), Number(offset + length)),
  },
  decompressHandlers: await loadDecompressHandlers(),
});
if (reader.header.profile !== "ros2") fail(`profile '${reader.header.profile}', not ros2`);

const WANT = { "/blf/odom": "nav_msgs/msg/Odometry", "/blf/pose": "geometry_msgs/msg/PoseStamped",
  "/blf/obstacles": "visualization_msgs/msg/MarkerArray" };
const decoders = new Map();  // channel id -> [topic, MessageReader]
for (const ch of reader.channelsById.values()) {
  const schema = reader.schemasById.get(ch.schemaId);
  if (WANT[ch.topic] !== schema?.name || schema.encoding !== "ros2msg" || ch.messageEncoding !== "cdr") {
    fail(`${ch.topic}: ${ch.messageEncoding} / ${schema?.encoding} ${schema?.name}`);
    continue;
  }
  try {
    const defs = parse(new TextDecoder().decode(schema.data), { ros2: true });
    decoders.set(ch.id, [ch.topic, new MessageReader(defs)]);
  } catch (e) {
    fail(`${schema.name}: the definition does not parse: ${e.message}`);
  }
}
for (const topic of Object.keys(WANT)) {
  if (![...decoders.values()].some(([t]) => t === topic)) fail(`no channel ${topic}`);
}

const byStamp = { "/blf/odom": new Map(), "/blf/pose": new Map() };
const counts = { "/blf/odom": 0, "/blf/pose": 0, "/blf/obstacles": 0 };
const markers = [];
for await (const m of reader.readMessages()) {
  const d = decoders.get(m.channelId);
  if (!d) continue;
  const [topic, r] = d;
  let msg;
  try {
    msg = r.readMessage(m.data);
  } catch (e) {
    fail(`${topic}: a message does not decode: ${e.message}`);
    continue;
  }
  ++counts[topic];
  const header = topic === "/blf/obstacles" ? msg.markers[0]?.header : msg.header;
  const stamp = BigInt(header.stamp.sec) * 1000000000n + BigInt(header.stamp.nanosec);
  if (stamp !== m.logTime) fail(`${topic}: header stamp ${stamp} != log time ${m.logTime}`);
  if (header.frame_id !== "world") fail(`${topic}: frame_id '${header.frame_id}'`);
  if (topic === "/blf/obstacles") markers.push(...msg.markers);
  else byStamp[topic].set(m.logTime, msg);
}

// odom: against the plant's own rows
const lines = (await readFile(trajectory, "utf8")).trim().split("\n");
const cols = lines[0].split(",");
const rows = lines.slice(1).map((l) => Object.fromEntries(l.split(",").map((v, i) => [cols[i], Number(v)])));
const near = (a, b, tol) => Math.abs(a - b) <= tol;
function quaternion(phi, theta, psi) {  // q = qz(psi) qy(theta) qx(phi), as R = Rz Ry Rx
  const [cr, sr, cp, sp, cy, sy] = [Math.cos(phi / 2), Math.sin(phi / 2), Math.cos(theta / 2),
    Math.sin(theta / 2), Math.cos(psi / 2), Math.sin(psi / 2)];
  return { x: sr * cp * cy - cr * sp * sy, y: cr * sp * cy + sr * cp * sy,
    z: cr * cp * sy - sr * sp * cy, w: cr * cp * cy + sr * sp * sy };
}
function rotation(phi, theta, psi) {  // Rz Ry Rx, rows
  const [c1, s1, c2, s2, c3, s3] = [Math.cos(phi), Math.sin(phi), Math.cos(theta), Math.sin(theta),
    Math.cos(psi), Math.sin(psi)];
  return [[c3 * c2, c3 * s2 * s1 - s3 * c1, c3 * s2 * c1 + s3 * s1],
    [s3 * c2, s3 * s2 * s1 + c3 * c1, s3 * s2 * c1 - c3 * s1],
    [-s2, c2 * s1, c2 * c1]];
}
let checkedRows = 0;
for (const row of rows) {
  const stamp = BigInt(Math.round(row.t_s * 1000)) * 1000000n;
  const odom = byStamp["/blf/odom"].get(stamp), pose = byStamp["/blf/pose"].get(stamp);
  if (!odom || !pose) { fail(`t = ${row.t_s}: no Odometry or PoseStamped`); continue; }
  for (const p of [odom.pose.pose, pose.pose]) {
    if (p.position.x !== row.px_m || p.position.y !== row.py_m || p.position.z !== row.pz_m) {
      fail(`t = ${row.t_s}: position ${JSON.stringify(p.position)} != the row's`);
    }
    const q = quaternion(row.roll_rad, row.pitch_rad, row.yaw_rad);
    const sign = Math.sign(p.orientation.w * q.w + p.orientation.x * q.x) || 1;  // q and -q agree
    for (const k of ["x", "y", "z", "w"]) {
      if (!near(p.orientation[k], sign * q[k], 1e-12)) fail(`t = ${row.t_s}: orientation.${k}`);
    }
  }
  const R = rotation(row.roll_rad, row.pitch_rad, row.yaw_rad);
  const v = [row.vx_m_s, row.vy_m_s, row.vz_m_s];
  const body = [0, 1, 2].map((j) => R[0][j] * v[0] + R[1][j] * v[1] + R[2][j] * v[2]);
  const lin = odom.twist.twist.linear, ang = odom.twist.twist.angular;
  if (!near(lin.x, body[0], 1e-9) || !near(lin.y, body[1], 1e-9) || !near(lin.z, body[2], 1e-9)) {
    fail(`t = ${row.t_s}: twist.linear is not R^T v`);
  }
  if (!near(ang.x, row.wx_rad_s, 1e-12) || !near(ang.y, row.wy_rad_s, 1e-12) || !near(ang.z, row.wz_rad_s, 1e-12)) {
    fail(`t = ${row.t_s}: twist.angular is not the body rate`);
  }
  if (odom.child_frame_id !== "base_link") fail(`child_frame_id '${odom.child_frame_id}'`);
  ++checkedRows;
}
if (checkedRows < 100) fail(`only ${checkedRows} rows checked`);

// markers: against the plant's metrics
const metrics = JSON.parse(await readFile(metricsFile, "utf8"));
const radius = Object.fromEntries(metrics.obstacles.map((o) => [o.id, o.safety_radius_m]));
for (const mk of markers) {
  if (mk.type !== 2 || mk.action !== 0 || mk.ns !== "obstacles") fail(`marker ${mk.id}: not an added SPHERE`);
  const d = 2 * radius[mk.id];
  if (!(mk.id in radius) || !near(mk.scale.x, d, 1e-12) || !near(mk.scale.z, d, 1e-12)) {
    fail(`marker ${mk.id}: scale ${mk.scale.x}, want ${d}`);
  }
}
if (markers.length === 0) fail("no markers");

console.log(JSON.stringify({ counts, checked_rows: checkedRows, markers: markers.length, errors }));
process.exit(errors.length ? 1 : 0);
