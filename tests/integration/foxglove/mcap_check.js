// Reads an MCAP file with Foxglove's own reader (@mcap/core's indexed reader, through the summary
// and the chunk indexes, zstd/lz4 chunks by @mcap/support's decompressors: what Foxglove and
// Lichtblick do when they open a file), and a second time front to back with the stream reader,
// every CRC checked. Prints one JSON line for export.sh to compare with the LCM log:
//   {"profile", "library", "channels": {topic: {"schema", "schema_encoding", "message_encoding",
//    "count", "parsed", "first_log_ns", "last_log_ns", "ordered"}}, "stream_records", "stream_messages"}
// Exit 1 with a one-line reason when the file does not open or a message is not JSON.
//   node mcap_check.js FILE.mcap
"use strict";
const fs = require("fs");
const { McapIndexedReader, McapStreamReader } = require("@mcap/core");
const { loadDecompressHandlers } = require("@mcap/support");

async function main(path) {
  const decompressHandlers = await loadDecompressHandlers();
  const fd = fs.openSync(path, "r");
  const size = BigInt(fs.fstatSync(fd).size);
  const readable = {
    size: async () => size,
    read: async (offset, length) => {
      const buf = Buffer.alloc(Number(length));
      fs.readSync(fd, buf, 0, buf.length, Number(offset));
      return buf;
    },
  };
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const out = { profile: reader.header.profile, library: reader.header.library, channels: {} };
  const decoder = new TextDecoder("utf-8", { fatal: true });
  for (const ch of reader.channelsById.values()) {
    const schema = reader.schemasById.get(ch.schemaId);
    JSON.parse(decoder.decode(schema.data)); // the JSON schema itself must parse
    out.channels[ch.topic] = {
      schema: schema.name, schema_encoding: schema.encoding, message_encoding: ch.messageEncoding,
      count: 0, parsed: 0, first_log_ns: null, last_log_ns: null, ordered: true,
      stats_count: Number(reader.statistics?.channelMessageCounts.get(ch.id) ?? -1n),
    };
  }
  for await (const m of reader.readMessages()) { // in log-time order, as a player plays them
    const c = out.channels[reader.channelsById.get(m.channelId).topic];
    JSON.parse(decoder.decode(m.data));
    c.count++, c.parsed++;
    const t = m.logTime.toString();
    if (c.last_log_ns !== null && m.logTime < BigInt(c.last_log_ns)) c.ordered = false;
    if (c.first_log_ns === null) c.first_log_ns = t;
    c.last_log_ns = t;
  }
  fs.closeSync(fd);
  const stream = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  stream.append(fs.readFileSync(path));
  out.stream_records = 0, out.stream_messages = 0;
  for (let r; (r = stream.nextRecord()); ) {
    out.stream_records++;
    if (r.type === "Message") out.stream_messages++;
  }
  if (!stream.done()) throw new Error("the stream reader did not reach the footer's magic");
  console.log(JSON.stringify(out));
}

main(process.argv[2]).catch((e) => {
  console.error(`mcap_check: ${process.argv[2]}: ${e.message}`);
  process.exit(1);
});
