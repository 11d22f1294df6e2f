// Reads an MCAP file written by rt::McapWriter with the reference TypeScript library, @mcap/core
// (pinned in package.json), twice: McapIndexedReader through the summary and the chunk and
// message indexes, McapStreamReader front to back with every chunk CRC checked. Both must find
// what the writer declared (EXPECTED.json from tests/rt/mcap_sample_writer).
//   node check_mcap.mjs FILE.mcap EXPECTED.json
// Exit status: 0 pass, 1 a mismatch (each one printed), 2 usage, 77 @mcap/core not installed.
import { open, readFile } from "node:fs/promises";

const [file, expectedPath] = process.argv.slice(2);
if (!file || !expectedPath) {
  console.error("usage: node check_mcap.mjs FILE.mcap EXPECTED.json");
  process.exit(2);
}

let mcap;
try {
  mcap = await import("@mcap/core");
} catch (error) {
  console.log(`skipped: @mcap/core cannot be loaded (${error.message}); run scripts/install-deps`);
  process.exit(77);
}
const { McapIndexedReader, McapStreamReader } = mcap;

const expected = JSON.parse(await readFile(expectedPath, "utf8"));
const failures = [];
function check(ok, what) {
  if (!ok) failures.push(what);
}

// Each message's payload as the sample writer made it: {"seq":n} on json channels, bytes
// (seq + i) mod 256 on the camera.
function checkPayload(reader, topic, encoding, message) {
  if (encoding === "json") {
    const value = JSON.parse(new TextDecoder().decode(message.data));
    check(value.seq === message.sequence, `${reader}: ${topic} message ${message.sequence}: payload seq ${value.seq}`);
    return;
  }
  const data = message.data;
  let ok = data.byteLength === 20000;
  for (let i = 0; ok && i < data.byteLength; i += 997) ok = data[i] === ((message.sequence + i) & 0xff);
  check(ok, `${reader}: ${topic} message ${message.sequence}: payload differs from the pattern`);
}

// Per topic: the message count, and sequences 0, 1, 2 ... in log-time order.
function checkCounts(reader, countsByTopic) {
  for (const channel of expected.channels) {
    const got = countsByTopic.get(channel.topic) ?? 0;
    check(got === channel.count, `${reader}: ${channel.topic}: ${got} messages, expected ${channel.count}`);
  }
  for (const topic of countsByTopic.keys()) {
    check(expected.channels.some((c) => c.topic === topic), `${reader}: unexpected topic ${topic}`);
  }
}

function checkChannels(reader, channelsById, schemaName) {
  check(channelsById.size === expected.channels.length,
        `${reader}: ${channelsById.size} channels, expected ${expected.channels.length}`);
  for (const want of expected.channels) {
    const channel = [...channelsById.values()].find((c) => c.topic === want.topic);
    check(channel !== undefined, `${reader}: no channel ${want.topic}`);
    if (!channel) continue;
    check(channel.messageEncoding === want.message_encoding,
          `${reader}: ${want.topic}: message encoding ${channel.messageEncoding}, expected ${want.message_encoding}`);
    check(schemaName(channel.schemaId) === want.schema,
          `${reader}: ${want.topic}: schema '${schemaName(channel.schemaId)}', expected '${want.schema}'`);
  }
}

function checkMetadata(reader, records) {
  const got = records.map((m) => ({ name: m.name, metadata: Object.fromEntries(m.metadata) }));
  check(JSON.stringify(got) === JSON.stringify(expected.metadata),
        `${reader}: metadata ${JSON.stringify(got)}, expected ${JSON.stringify(expected.metadata)}`);
}

// McapIndexedReader: footer, summary, statistics, chunk indexes, message indexes.
async function readIndexed() {
  const handle = await open(file, "r");
  try {
    const size = BigInt((await handle.stat()).size);
    const readable = {
      size: async () => size,
      read: async (offset, length) => {
        const buffer = new Uint8Array(Number(length));
        const { bytesRead } = await handle.read(buffer, 0, buffer.byteLength, Number(offset));
        if (bytesRead !== buffer.byteLength) throw new Error(`short read at ${offset}: ${bytesRead} of ${length}`);
        return buffer;
      },
    };
    const reader = await McapIndexedReader.Initialize({ readable });
    const name = "McapIndexedReader";
    check(reader.header.library === expected.library,
          `${name}: library '${reader.header.library}', expected '${expected.library}'`);
    checkChannels(name, reader.channelsById, (id) => (id === 0 ? "" : reader.schemasById.get(id)?.name));
    check(reader.chunkIndexes.length >= expected.min_chunks,
          `${name}: ${reader.chunkIndexes.length} chunks, expected at least ${expected.min_chunks}`);

    // The statistics record: per-channel counts, the total, the metadata count.
    const stats = reader.statistics;
    check(stats !== undefined, `${name}: no statistics record`);
    const total = expected.channels.reduce((sum, c) => sum + c.count, 0);
    if (stats) {
      check(stats.messageCount === BigInt(total), `${name}: statistics count ${stats.messageCount}, expected ${total}`);
      check(stats.chunkCount === reader.chunkIndexes.length,
            `${name}: statistics chunk count ${stats.chunkCount}, expected ${reader.chunkIndexes.length}`);
      check(stats.metadataCount === expected.metadata.length,
            `${name}: statistics metadata count ${stats.metadataCount}, expected ${expected.metadata.length}`);
      for (const [id, count] of stats.channelMessageCounts) {
        const topic = reader.channelsById.get(id)?.topic;
        const want = expected.channels.find((c) => c.topic === topic);
        check(want !== undefined && count === BigInt(want.count),
              `${name}: statistics: channel ${id} (${topic}) has ${count} messages, expected ${want?.count}`);
      }
    }

    const counts = new Map();
    const lastLogTime = new Map();
    for await (const message of reader.readMessages({ validateCrcs: true })) {
      const channel = reader.channelsById.get(message.channelId);
      const n = counts.get(channel.topic) ?? 0;
      check(message.sequence === n, `${name}: ${channel.topic}: sequence ${message.sequence} where ${n} was due`);
      check((lastLogTime.get(channel.topic) ?? -1n) < message.logTime, `${name}: ${channel.topic}: log time went back`);
      checkPayload(name, channel.topic, channel.messageEncoding, message);
      counts.set(channel.topic, n + 1);
      lastLogTime.set(channel.topic, message.logTime);
    }
    checkCounts(name, counts);

    const metadata = [];
    for await (const record of reader.readMetadata()) metadata.push(record);
    checkMetadata(name, metadata);
    return total;
  } finally {
    await handle.close();
  }
}

// McapStreamReader: the whole file fed in 64 KiB pieces, records as they come.
async function readStream() {
  const name = "McapStreamReader";
  const bytes = await readFile(file);
  const reader = new McapStreamReader({ validateCrcs: true });
  const schemas = new Map();
  const channels = new Map();
  const counts = new Map();
  const metadata = [];
  const seen = new Set();
  let dataSectionDone = false;
  for (let at = 0; at < bytes.byteLength; at += 65536) {
    reader.append(bytes.subarray(at, Math.min(at + 65536, bytes.byteLength)));
    for (let record; (record = reader.nextRecord());) {
      seen.add(record.type);
      if (record.type === "DataEnd") dataSectionDone = true;
      if (dataSectionDone) continue;  // the summary repeats schemas and channels
      if (record.type === "Schema") schemas.set(record.id, record);
      if (record.type === "Channel") channels.set(record.id, record);
      if (record.type === "Metadata") metadata.push(record);
      if (record.type === "Message") {
        const channel = channels.get(record.channelId);
        counts.set(channel.topic, (counts.get(channel.topic) ?? 0) + 1);
        checkPayload(name, channel.topic, channel.messageEncoding, record);
      }
    }
  }
  check(reader.done(), `${name}: did not reach the footer and the closing magic`);
  for (const type of ["Header", "MessageIndex", "DataEnd", "ChunkIndex", "Statistics", "MetadataIndex", "SummaryOffset", "Footer"]) {
    check(seen.has(type), `${name}: no ${type} record`);
  }
  checkChannels(name, channels, (id) => (id === 0 ? "" : schemas.get(id)?.name));
  checkCounts(name, counts);
  checkMetadata(name, metadata);
}

try {
  const total = await readIndexed();
  await readStream();
  if (failures.length === 0) {
    const counts = expected.channels.map((c) => `${c.topic} ${c.count}`).join(", ");
    console.log(`${file}: @mcap/core ${total} messages (${counts}) through both readers`);
  }
} catch (error) {
  failures.push(`@mcap/core refused the file: ${error.stack ?? error}`);
}
for (const failure of failures) console.error(`FAIL ${failure}`);
process.exit(failures.length === 0 ? 0 : 1);
