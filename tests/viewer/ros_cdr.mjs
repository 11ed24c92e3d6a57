// Reads and writes ROS 2 CDR with Foxglove's own libraries, as a check of l2e's ROS 2 messages
// against an implementation that shares no code with rosbags (tests/ros/test_messages.py).
//
//   node ros_cdr.mjs < REQUEST.json   -> JSON on stdout
//
// REQUEST: {"decode": [{"type": "nav_msgs/OccupancyGrid", "hex": "..."}],
//           "encode": [{"type": "geometry_msgs/PoseStamped", "message": {...}}]}
// Types are ROS 2 Jazzy's (@foxglove/rosmsg-msgs-common), read by @foxglove/rosmsg2-serialization's
// MessageReader and written by its MessageWriter. Typed arrays come back as plain arrays, int64s
// as numbers.

import { readFileSync } from "node:fs";

import { ros2jazzy } from "@foxglove/rosmsg-msgs-common";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";

function definitions(type) {
  // the root first, then every type it uses, as the reader and writer expect
  const out = [];
  const seen = new Set();
  const visit = (name) => {
    if (seen.has(name)) return;
    seen.add(name);
    const definition = ros2jazzy[name];
    if (definition === undefined) throw new Error(`unknown type ${name}`);
    out.push(definition);
    for (const field of definition.definitions) {
      if (field.isComplex && !field.isConstant) visit(field.type);
    }
  };
  visit(type);
  return out;
}

function plain(value) {
  if (typeof value === "bigint") return Number(value);
  if (ArrayBuffer.isView(value)) return Array.from(value, plain);
  if (Array.isArray(value)) return value.map(plain);
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, plain(v)]));
  }
  return value;
}


const request = JSON.parse(readFileSync(0, "utf8"));
const result = { decoded: [], encoded: [] };
for (const item of request.decode ?? []) {
  const reader = new MessageReader(definitions(item.type));
  result.decoded.push(plain(reader.readMessage(Buffer.from(item.hex, "hex"))));
}
for (const item of request.encode ?? []) {
  const writer = new MessageWriter(definitions(item.type));
  result.encoded.push(Buffer.from(writer.writeMessage(item.message)).toString("hex"));
}
process.stdout.write(JSON.stringify(result));
