#!/usr/bin/env node
// The mirror's payloads as a ROS 2 subscriber decodes them (docs/ros2.md): what blf_ros2_probe
// took off the wire, decoded with @foxglove/rosmsg (ros2msg definitions) and
// @foxglove/rosmsg2-serialization, against the plant's trajectory.csv.
//
//   node ros2_wire_check.mjs PROBE.json --trajectory trajectory.csv --obstacles N
//
// Checks (each failure listed; exit 1 if any): every payload decodes; every Odometry and
// PoseStamped whose stamp has a trajectory row carries that row's position exactly and the
// child frame base_link; each MarkerArray holds N spheres (type 2, action ADD) of positive
// diameter. Prints a JSON summary line. Exit 0 all good, 1 a check failed, 2 bad usage.
import { readFile } from "node:fs/promises";

import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const args = process.argv.slice(2);
const opt = (name) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : undefined;
};
const file = args[0], trajectory = opt("--trajectory"), obstacles = Number(opt("--obstacles"));
if (!file || file.startsWith("--") || !trajectory || !Number.isInteger(obstacles)) {
  console.error("usage: node ros2_wire_check.mjs PROBE.json --trajectory trajectory.csv --obstacles N");
  process.exit(2);
}
const errors = [];
const fail = (what) => { if (errors.length < 20) errors.push(what); };
const probe = JSON.parse(await readFile(file, "utf8"));
const TYPE = { "rt/blf/odom": "nav_msgs/msg/Odometry", "rt/blf/pose": "geometry_msgs/msg/PoseStamped",
  "rt/blf/obstacles": "visualization_msgs/msg/MarkerArray" };

const lines = (await readFile(trajectory, "utf8")).trim().split("\n");
const cols = lines[0].split(",");
const rows = new Map(lines.slice(1).map((l) => {
  const r = Object.fromEntries(l.split(",").map((v, i) => [cols[i], Number(v)]));
  return [BigInt(Math.round(r.t_s * 1000)) * 1000000n, r];
}));

const counts = {}, compared = {};
for (const [topic, type] of Object.entries(TYPE)) {
  const reader = new MessageReader(parse(probe.definitions[type].schema, { ros2: true }));
  counts[topic] = 0;
  compared[topic] = 0;
  for (const hex of probe.samples[topic] ?? []) {
    let m;
    try {
      m = reader.readMessage(Buffer.from(hex, "hex"));
    } catch (e) {
      fail(`${topic}: a payload does not decode: ${e.message}`);
      continue;
    }
    ++counts[topic];
    if (topic === "rt/blf/obstacles") {
      if (m.markers.length !== obstacles) fail(`${topic}: ${m.markers.length} markers, want ${obstacles}`);
      for (const mk of m.markers) {
        if (mk.type !== 2 || mk.action !== 0 || !(mk.scale.x > 0)) fail(`${topic}: marker ${mk.id} is no sphere`);
      }
      continue;
    }
    const stamp = BigInt(m.header.stamp.sec) * 1000000000n + BigInt(m.header.stamp.nanosec);
    const row = rows.get(stamp);
    if (!row) continue;  // the trajectory is decimated
    const p = topic === "rt/blf/odom" ? m.pose.pose.position : m.pose.position;
    if (p.x !== row.px_m || p.y !== row.py_m || p.z !== row.pz_m) {
      fail(`${topic} at ${stamp} ns: position ${JSON.stringify(p)} is not the plant's`);
    }
    if (topic === "rt/blf/odom" && m.child_frame_id !== "base_link") fail(`child_frame_id ${m.child_frame_id}`);
    if (m.header.frame_id !== "world") fail(`${topic}: frame_id ${m.header.frame_id}`);
    ++compared[topic];
  }
  if (counts[topic] === 0) fail(`nothing received on ${topic}`);
}
console.log(JSON.stringify({ counts, compared, errors }));
process.exit(errors.length ? 1 : 0);
