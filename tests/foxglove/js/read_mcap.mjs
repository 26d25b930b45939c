// An independent reader of a proxops run.mcap: the TypeScript MCAP library
// (@mcap/core, the one Foxglove itself uses) reads the indexed file, and every
// protobuf message is decoded with the schema stored in the file
// (@mcap/support builds the protobufjs types from the FileDescriptorSet).
// Prints one JSON object on stdout; the Python test compares it with its own
// reading. Usage: node read_mcap.mjs run.mcap
import { open } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";

const path = process.argv[2];
const handle = await open(path, "r");
const size = (await handle.stat()).size;
const readable = {
  size: async () => BigInt(size),
  read: async (offset, length) => {
    const buf = new Uint8Array(Number(length));
    await handle.read(buf, 0, Number(length), Number(offset));
    return buf;
  },
};

const reader = await McapIndexedReader.Initialize({
  readable,
  decompressHandlers: await loadDecompressHandlers(),
});

const types = new Map(); // schema id -> protobufjs Type
const topics = {};
let total = 0;
let lastLogTime = -1n;
let outOfOrder = 0;
const toObject = (type, data) =>
  type.toObject(type.decode(data), { longs: Number, bytes: Array, defaults: true });

for await (const msg of reader.readMessages()) {
  total += 1;
  if (msg.logTime < lastLogTime) outOfOrder += 1;
  lastLogTime = msg.logTime;
  const channel = reader.channelsById.get(msg.channelId);
  const schema = reader.schemasById.get(channel.schemaId);
  const entry = (topics[channel.topic] ??= {
    count: 0,
    schema: schema.name,
    schemaEncoding: schema.encoding,
    messageEncoding: channel.messageEncoding,
    logTimes: [],
  });
  entry.count += 1;
  if (entry.logTimes.length < 3) entry.logTimes.push(Number(msg.logTime));
  if (channel.messageEncoding !== "protobuf") continue;
  let type = types.get(schema.id);
  if (type === undefined) {
    type = protobufFromBinaryDescriptor(schema.data).lookupType(schema.name);
    types.set(schema.id, type);
  }
  const obj = toObject(type, msg.data);
  const stamp = obj.timestamp ?? obj.transforms?.[0]?.timestamp ?? obj.entities?.[0]?.timestamp ??
    obj.texts?.[0]?.timestamp ?? obj.circles?.[0]?.timestamp;
  if (stamp !== undefined && stamp.seconds * 1e9 + stamp.nanos !== Number(msg.logTime)) {
    entry.stampMismatch = (entry.stampMismatch ?? 0) + 1;
  }
  if (entry.sample !== undefined) continue;
  // one decoded sample per topic, reduced to what the test compares
  if (schema.name === "foxglove.CompressedImage") {
    entry.sample = { format: obj.format, frameId: obj.frame_id ?? obj.frameId, bytes: obj.data.length,
                     head: obj.data.slice(0, 3) };
  } else if (schema.name === "foxglove.FrameTransforms") {
    entry.sample = { children: obj.transforms.map((t) => t.child_frame_id ?? t.childFrameId) };
  } else if (schema.name === "foxglove.SceneUpdate") {
    entry.sample = { ids: obj.entities.map((e) => e.id) };
  } else if (schema.name === "foxglove.CameraCalibration") {
    entry.sample = { width: obj.width, height: obj.height, K: obj.K ?? obj.k };
  } else if (schema.name === "foxglove.PoseInFrame") {
    entry.sample = { frameId: obj.frame_id ?? obj.frameId, position: obj.pose.position };
  } else if (schema.name === "foxglove.ImageAnnotations") {
    entry.sample = { circles: obj.circles.map((c) => [c.position.x, c.position.y]),
                     points: obj.points.map((p) => p.points.length),
                     texts: obj.texts.map((t) => t.text) };
  }
}
await handle.close();
console.log(JSON.stringify({ total, outOfOrder, topics }));
