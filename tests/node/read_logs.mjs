// The independent reader: every MCAP log the C++ tests wrote is read here with the MCAP project's
// own TypeScript reader (streamed and indexed, CRCs checked, plus our own CRC of the data section
// and summary), each protobuf message decoded with the schema from the file alone (protobufjs), and
// everything compared with the `.expect.json` sidecar the C++ test wrote beside the log.
//
// Usage: node read_logs.mjs DIR   (exit 0 when every log agrees)
import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers, protobufFromBinaryDescriptor } from "@mcap/support";
import { open, readdir, readFile } from "node:fs/promises";
import { existsSync } from "node:fs";
import path from "node:path";
import assert from "node:assert/strict";

const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; n++) {
    let c = n;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();

function crc32(bytes) {
  let c = 0xffffffff;
  for (let i = 0; i < bytes.length; i++) c = CRC_TABLE[(c ^ bytes[i]) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

const b64 = (u8) => Buffer.from(u8.buffer, u8.byteOffset, u8.byteLength).toString("base64");

// protobufjs decoding into the canonical form the C++ side writes (tests' canonical_json).
const decoders = new Map();
function decode(schema, data) {
  let type = decoders.get(schema);
  if (!type) {
    const root = protobufFromBinaryDescriptor(schema.data);
    type = root.lookupType(schema.name);
    decoders.set(schema, type);
  }
  const message = type.decode(data);
  return type.toObject(message, { longs: String, enums: Number, bytes: String, defaults: false, arrays: false });
}

// Streamed pass: every record, CRCs checked by the reader; our own data-section and summary CRCs.
function streamRecords(bytes, decompressHandlers) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const records = [];
  for (let r; (r = reader.nextRecord()); ) records.push(r);
  assert.ok(reader.done(), "stream reader did not reach the end of the file");
  return records;
}

function checkOwnCrcs(bytes, indexed) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const dataEnd = Number(indexed.dataEndOffset);
  const stored = view.getUint32(dataEnd + 9, true);
  if (stored !== 0) assert.equal(crc32(bytes.subarray(0, dataEnd)), stored, "data section CRC");
  const footerAt = bytes.length - 8 - 29;
  const { summaryStart, summaryCrc } = indexed.footer;
  const start = summaryStart === 0n ? footerAt : Number(summaryStart);
  if (summaryCrc !== 0) assert.equal(crc32(bytes.subarray(start, footerAt + 25)), summaryCrc, "summary CRC");
}

const order = (a, b) =>
  a.log_time === b.log_time ? (a.topic === b.topic ? a.sequence - b.sequence : a.topic < b.topic ? -1 : 1)
                            : BigInt(a.log_time) < BigInt(b.log_time) ? -1 : 1;

async function checkFile(file, decompressHandlers) {
  const bytes = new Uint8Array(await readFile(file));
  const streamed = streamRecords(bytes, decompressHandlers);
  const handle = await open(file, "r");
  try {
    const indexed = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
    checkOwnCrcs(bytes, indexed);
    const got = [];
    let decoded = 0;
    for await (const m of indexed.readMessages({ validateCrcs: true })) {
      const channel = indexed.channelsById.get(m.channelId);
      const schema = indexed.schemasById.get(channel.schemaId);
      const entry = { topic: channel.topic, sequence: m.sequence, log_time: String(m.logTime),
                      publish_time: String(m.publishTime), data_base64: b64(m.data) };
      if (schema && schema.encoding === "protobuf" && channel.messageEncoding === "protobuf") {
        entry.decoded = decode(schema, m.data);
        decoded++;
      }
      got.push(entry);
    }
    const streamedMessages = streamed.filter((r) => r.type === "Message").length;
    assert.equal(streamedMessages, got.length, "streamed and indexed message counts");
    if (indexed.statistics) assert.equal(Number(indexed.statistics.messageCount), got.length, "statistics.message_count");
    const attachments = [];
    for await (const a of indexed.readAttachments({ validateCrcs: true })) attachments.push(a);
    const metadata = [];
    for await (const m of indexed.readMetadata()) metadata.push(m);

    const sidecarPath = `${file}.expect.json`;
    if (!existsSync(sidecarPath)) return { messages: got.length, decoded, compared: false };
    const expected = JSON.parse(await readFile(sidecarPath, "utf8"));
    const want = [...expected.messages].sort(order);
    got.sort(order);
    assert.equal(got.length, want.length, "message count against the sidecar");
    for (let i = 0; i < want.length; i++) {
      const { decoded: wantDecoded, ...wantRaw } = want[i];
      const { decoded: gotDecoded, ...gotRaw } = got[i];
      assert.deepEqual(gotRaw, wantRaw, `message ${i}`);
      if (wantDecoded !== undefined) assert.deepEqual(gotDecoded, wantDecoded, `decoded message ${i} (${want[i].topic})`);
    }
    assert.deepEqual(
      attachments.map((a) => ({ name: a.name, media_type: a.mediaType, log_time: String(a.logTime),
                                create_time: String(a.createTime), data_base64: b64(a.data) })),
      expected.attachments, "attachments");
    assert.deepEqual(metadata.map((m) => ({ name: m.name, metadata: Object.fromEntries(m.metadata) })),
                     expected.metadata, "metadata");
    assert.deepEqual([...indexed.schemasById.values()].map((s) => s.name).sort(), [...expected.schemas].sort(), "schemas");
    return { messages: got.length, decoded, compared: true };
  } finally {
    await handle.close();
  }
}

const dir = process.argv[2];
if (!dir) {
  console.error("usage: node read_logs.mjs DIR");
  process.exit(2);
}
const files = (await readdir(dir)).filter((f) => f.endsWith(".mcap")).sort();
const decompressHandlers = await loadDecompressHandlers();
let passed = 0, failed = 0, compared = 0;
for (const name of files) {
  try {
    const r = await checkFile(path.join(dir, name), decompressHandlers);
    passed++;
    if (r.compared) compared++;
    console.log(`ok ${name}: ${r.messages} messages, ${r.decoded} decoded from the file's schemas${r.compared ? ", equal to what C++ wrote" : ""}`);
  } catch (e) {
    failed++;
    console.log(`not ok ${name}: ${e.message}`);
  }
}
// A reader that read nothing proves nothing.
if (compared < 3) {
  console.log(`not ok: only ${compared} logs had sidecars to compare against`);
  failed++;
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
