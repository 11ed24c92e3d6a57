// Decodes an MCAP file the way Foxglove and Lichtblick do, and checks what they would draw.
//
//   node decode_mcap.mjs FILE.mcap     -> one JSON report on stdout (tests/viewer/test_decode.py)
//
// The reading is the viewers' own libraries: @mcap/core's stream reader with @mcap/support's
// decompression, protobufjs building the types from each channel's FileDescriptorSet (with
// google.protobuf.Timestamp/Duration read as {sec, nsec}, as the viewers do), JSON.parse for JSON
// channels, whose JSON schema must have `properties` (a viewer's JSON schema parser requires them).
// Every foxglove.* message is then validated against Foxglove's official JSON schema
// (@foxglove/schemas, bytes as base64 as that schema says), and every JSON message against its
// channel's own schema, with Ajv. Anything a viewer would not show is an entry of `errors`.

import { readFileSync } from "node:fs";

import { McapStreamReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import * as foxgloveSchemas from "@foxglove/schemas/jsonschema.js";
import Ajv from "ajv";
import protobufjs from "protobufjs";
import descriptor from "protobufjs/ext/descriptor/index.js";

const MAX_ERRORS = 50;

function asSecNsec(type) {
  // protobuf's Timestamp and Duration are {seconds: int64, nanos}; viewers read {sec, nsec}
  if (!(type instanceof protobufjs.Type)) return;
  type.setup();
  const toObject = type.toObject;
  type.toObject = (message, options) => {
    const result = toObject.call(type, message, options);
    return { sec: Number(result.seconds ?? 0), nsec: Number(result.nanos ?? 0) };
  };
}

function protobufDecoder(schema) {
  const root = protobufjs.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(schema.data));
  root.resolveAll();
  asSecNsec(root.lookup(".google.protobuf.Timestamp"));
  asSecNsec(root.lookup(".google.protobuf.Duration"));
  const type = root.lookupType(schema.name);
  return (data) => type.toObject(type.decode(data), { defaults: true, longs: Number, enums: Number });
}

// The JSON schema types a viewer's parser turns into message definitions (Lichtblick's
// parseJsonSchema): one type string per field, objects with properties, arrays with typed items.
// Any other field type (a list of types, "null", none) makes it reject the whole channel.
const FIELD_TYPES = new Set(["boolean", "string", "number", "integer", "object", "array"]);
const ITEM_TYPES = new Set(["boolean", "string", "number", "integer", "object"]);

function checkViewerSchema(schema, path) {
  if (schema.type !== "object" || typeof schema.properties !== "object") {
    throw new Error(`${path}: a JSON schema object needs "type": "object" and "properties"`);
  }
  for (const [name, field] of Object.entries(schema.properties)) {
    const at = `${path}.${name}`;
    if (!FIELD_TYPES.has(field.type)) throw new Error(`${at}: unsupported type ${JSON.stringify(field.type)}`);
    if (field.type === "string" && field.contentEncoding !== undefined && field.contentEncoding !== "base64") {
      throw new Error(`${at}: unsupported contentEncoding ${field.contentEncoding}`);
    }
    if (field.type === "object") checkViewerSchema(field, at);
    if (field.type === "array") {
      if (!field.items || !ITEM_TYPES.has(field.items.type)) {
        throw new Error(`${at}: unsupported array item type ${JSON.stringify(field.items?.type)}`);
      }
      if (field.items.type === "object") checkViewerSchema(field.items, `${at}[]`);
    }
  }
}

function jsonDecoder(schema) {
  const parsed = JSON.parse(new TextDecoder().decode(schema.data));
  checkViewerSchema(parsed, schema.name);
  const decoder = new TextDecoder();
  return { decode: (data) => JSON.parse(decoder.decode(data)), schema: parsed };
}

// bytes as the official JSON schemas have them: base64 strings
function asJson(value) {
  if (value instanceof Uint8Array) return Buffer.from(value).toString("base64");
  if (Array.isArray(value)) return value.map(asJson);
  if (value && typeof value === "object") {
    return Object.fromEntries(Object.entries(value).map(([k, v]) => [k, asJson(v)]));
  }
  return value;
}

function gridCells(grid) {
  const rows = grid.row_stride > 0 ? grid.data.length / grid.row_stride : 0;
  const problems = [];
  if (!Number.isInteger(rows) || rows <= 0) problems.push(`grid: ${grid.data.length} bytes is not rows x row_stride ${grid.row_stride}`);
  if (grid.column_count * grid.cell_stride > grid.row_stride) problems.push("grid: column_count x cell_stride exceeds row_stride");
  if (grid.fields.length === 0) problems.push("grid: no fields");
  return { rows, columns: grid.column_count, problems };
}

async function main() {
  const path = process.argv[2];
  const reader = new McapStreamReader({ decompressHandlers: await loadDecompressHandlers(), validateCrcs: true });
  reader.append(readFileSync(path));
  const ajv = new Ajv({ strict: false, allErrors: false });
  const schemas = new Map();
  const channels = new Map();
  const report = { channels: {}, errors: [], grid: null, frames: [] };
  const error = (message) => { if (report.errors.length < MAX_ERRORS) report.errors.push(message); };
  const lastLogTime = new Map();

  for (let record; (record = reader.nextRecord()); ) {
    if (record.type === "Schema") schemas.set(record.id, record);
    else if (record.type === "Channel") {
      if (report.channels[record.topic]) continue; // the summary repeats the channels
      const schema = schemas.get(record.schemaId);
      const entry = { topic: record.topic, schema: schema?.name, encoding: record.messageEncoding, messages: 0 };
      report.channels[record.topic] = entry;
      try {
        if (record.messageEncoding === "protobuf") {
          const official = foxgloveSchemas[schema.name.replace(/^foxglove\./, "")];
          if (!schema.name.startsWith("foxglove.") || !official) throw new Error(`${schema.name}: not a Foxglove type`);
          channels.set(record.id, { entry, decode: protobufDecoder(schema), validate: ajv.compile(official), toJson: asJson });
        } else if (record.messageEncoding === "json") {
          const { decode, schema: parsed } = jsonDecoder(schema);
          channels.set(record.id, { entry, decode, validate: ajv.compile(parsed), toJson: (m) => m });
        } else throw new Error(`encoding ${record.messageEncoding} is not read here`);
      } catch (e) {
        error(`${record.topic}: ${e.message}`);
      }
    } else if (record.type === "Message") {
      const channel = channels.get(record.channelId);
      if (!channel) continue;
      const { entry } = channel;
      entry.messages += 1;
      const previous = lastLogTime.get(record.channelId) ?? 0n;
      if (record.logTime < previous) error(`${entry.topic}: log time goes back`);
      lastLogTime.set(record.channelId, record.logTime);
      let message;
      try {
        message = channel.decode(record.data);
      } catch (e) {
        error(`${entry.topic}: cannot decode: ${e.message}`);
        continue;
      }
      if (!channel.validate(channel.toJson(message))) {
        error(`${entry.topic}: ${ajv.errorsText(channel.validate.errors)}`);
      }
      const stamp = message.timestamp ?? message.entities?.[0]?.timestamp;
      if (stamp && entry.encoding === "protobuf") {
        const stampNs = BigInt(stamp.sec) * 1000000000n + BigInt(stamp.nsec);
        if (stampNs !== record.logTime) error(`${entry.topic}: header stamp ${stampNs} is not the log time ${record.logTime}`);
      }
      if (entry.schema === "foxglove.Grid") {
        const cells = gridCells(message);
        cells.problems.forEach(error);
        report.grid = { rows: cells.rows, columns: cells.columns, frame_id: message.frame_id, cells: message.data.length / message.cell_stride };
      } else if (entry.schema === "foxglove.FrameTransform") {
        report.frames.push(`${message.parent_frame_id}->${message.child_frame_id}`);
      } else if (entry.schema === "foxglove.SceneUpdate") {
        entry.entities = message.entities.map((e) => `${e.id}:${e.spheres.length + e.lines.length}`);
      }
    }
  }
  report.frames = [...new Set(report.frames)];
  report.complete = reader.done();
  console.log(JSON.stringify(report));
}

main().catch((e) => {
  console.log(JSON.stringify({ errors: [`reader: ${e.message}`] }));
  process.exitCode = 1;
});
