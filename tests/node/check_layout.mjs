// The Foxglove/Lichtblick layout in docs/foxglove against a real pivot run log, read with the MCAP
// project's own reader: every topic a panel names is a channel of the log with messages, every
// plotted message path is a number in the decoded messages, and every point-cloud colour field is
// one of the cloud's fields. A layout that names a topic or a field pivot does not write fails.
//
// Usage: node check_layout.mjs LAYOUT.json RUN.mcap   (exit 0 when the layout fits the log)
import { McapIndexedReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";
import { open, readFile } from "node:fs/promises";
import assert from "node:assert/strict";

const [layoutPath, logPath] = process.argv.slice(2);
if (!layoutPath || !logPath) {
  console.error("usage: node check_layout.mjs LAYOUT.json RUN.mcap");
  process.exit(2);
}
const layout = JSON.parse(await readFile(layoutPath, "utf8"));

// What the panels ask for: topics, plotted paths (topic.field.field), point-cloud colour fields.
const topics = new Set();
const paths = [];
const colorFields = [];
for (const [id, config] of Object.entries(layout.configById)) {
  const kind = id.split("!")[0];
  if (kind === "3D" || kind === "Image") {
    for (const [topic, settings] of Object.entries(config.topics ?? {})) {
      topics.add(topic);
      if (settings.colorField) colorFields.push({ topic, field: settings.colorField });
    }
    for (const key of ["imageTopic", "calibrationTopic"])
      if (config.imageMode?.[key]) topics.add(config.imageMode[key]);
  } else if (kind === "Plot") {
    for (const p of config.paths) {
      const [topic, ...fields] = p.value.split(".");
      topics.add(topic);
      paths.push({ topic, fields });
    }
  } else if (kind === "RawMessages") {
    topics.add(config.topicPath.split(".")[0]);
  }
}
// Every panel the layout tree places is configured, and every configured panel is placed.
const placed = [];
(function walk(node) {
  if (typeof node === "string") placed.push(node);
  else for (const k of ["first", "second"]) walk(node[k]);
})(layout.layout);
assert.deepEqual([...placed].sort(), Object.keys(layout.configById).sort(), "panels placed vs configured");

const handle = await open(logPath, "r");
const reader = await McapIndexedReader.Initialize({
  readable: new FileHandleReadable(handle),
  decompressHandlers: await loadDecompressHandlers(),
});
const byTopic = new Map([...reader.channelsById.values()].map((c) => [c.topic, c]));
for (const topic of topics) {
  const channel = byTopic.get(topic);
  assert.ok(channel, `the layout names ${topic}, which the log has no channel for`);
  const count = reader.statistics?.channelMessageCounts.get(channel.id) ?? 0n;
  assert.ok(count > 0n, `${topic} has no messages in the log`);
}

const decoders = new Map();
const seen = new Map(paths.map((p) => [p.topic + "." + p.fields.join("."), 0]));
const fieldsSeen = new Map(colorFields.map((c) => [c.topic, null]));
const wanted = new Set([...paths.map((p) => p.topic), ...colorFields.map((c) => c.topic)]);
for await (const m of reader.readMessages({ topics: [...wanted] })) {
  const channel = reader.channelsById.get(m.channelId);
  const schema = reader.schemasById.get(channel.schemaId);
  let type = decoders.get(schema.id);
  if (!type) {
    type = protobufFromBinaryDescriptor(schema.data).lookupType(schema.name);
    decoders.set(schema.id, type);
  }
  const object = type.toObject(type.decode(m.data), { longs: Number, enums: String, defaults: true });
  for (const p of paths) {
    if (p.topic !== channel.topic) continue;
    let v = object;
    for (const f of p.fields) v = v?.[f];
    const key = p.topic + "." + p.fields.join(".");
    if (typeof v === "number" && Number.isFinite(v)) seen.set(key, seen.get(key) + 1);
  }
  if (fieldsSeen.has(channel.topic) && fieldsSeen.get(channel.topic) === null)
    fieldsSeen.set(channel.topic, (object.fields ?? []).map((f) => f.name));
}
await handle.close();
for (const [key, n] of seen) assert.ok(n > 0, `the plotted path ${key} is not a number in any message`);
for (const { topic, field } of colorFields)
  assert.ok(fieldsSeen.get(topic)?.includes(field), `${topic} has no field ${field} to colour by (it has ${fieldsSeen.get(topic)})`);

console.log(`layout ${layoutPath}: ${placed.length} panels, ${topics.size} topics, ${paths.length} plotted paths fit ${logPath}`);
