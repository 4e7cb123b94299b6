#!/usr/bin/env node
// Reads MCAP recordings with Foxglove's own TypeScript stack, the one Foxglove Studio uses:
// @mcap/core (McapIndexedReader for finished files, McapStreamReader otherwise), the chunk
// decompressors of @mcap/support (@foxglove/wasm-zstd, -lz4, -bz2), @foxglove/rosmsg's
// `parse(text, {ros2: true})` on each ros2msg schema, and @foxglove/rosmsg2-serialization's
// CDR MessageReader on every message.
//
//   node decode_bags.mjs [--dump PATH] [--quiet] [FILE.mcap ...]   (default: ../../bags/*.mcap)
//
// Checks, per file (any failure: a message on stderr naming the file, exit status 1):
//   - header profile "ros2"; every channel: message encoding "cdr", a schema whose encoding is
//     "ros2msg" and whose name is pkg/msg/Type; every schema parses; every chunk CRC is valid;
//   - every message decodes: CDR little-endian encapsulation (00 01), and the decoder consumes the
//     whole payload (no trailing bytes beyond the padding the encapsulation options announce);
//   - a finished (indexed) file is read twice, indexed (log-time order, as Studio plays it) and
//     streamed (file order): the same messages, byte for byte;
//   - messages per channel == the Statistics record (and its total, start and end times), and
//     == the `flapwing.published` metadata record where the file has one.
// An unfinished file (no summary/footer, e.g. after a crash) is streamed: the messages of its
// complete chunks are checked and the unreadable tail is reported, as Studio shows such a file.
// --dump PATH writes one JSON line per message, in the indexed reader's order (log time, ties in
// file order; file order for a streamed file): {file, topic, schema, log_time, publish_time,
// sequence, value}. In `value`, BigInt
// (int64/uint64) is a decimal string, typed arrays are arrays, and the floats JSON cannot hold
// are the strings "NaN", "Infinity", "-Infinity" and "-0" (negative zero). Times (ns) are strings.
// Prints one summary line per file on stdout.

import { open, readFile, readdir, writeFile } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";

import { McapIndexedReader, McapStreamReader } from "@mcap/core";
import { FileHandleReadable } from "@mcap/nodejs";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader } from "@foxglove/rosmsg2-serialization";

const HERE = path.dirname(fileURLToPath(import.meta.url));

class CheckError extends Error {}
function fail(file, what) {
  throw new CheckError(`${path.basename(file)}: ${what}`);
}

/** A decoded value as JSON-safe data (see the header comment). */
function jsonable(v) {
  switch (typeof v) {
    case "bigint":
      return v.toString();
    case "number":
      if (Number.isNaN(v)) return "NaN";
      if (v === Infinity) return "Infinity";
      if (v === -Infinity) return "-Infinity";
      if (Object.is(v, -0)) return "-0";
      return v;
    case "string":
    case "boolean":
      return v;
    case "object": {
      if (v === null) return null;
      if (ArrayBuffer.isView(v) || Array.isArray(v)) return Array.from(v, jsonable);
      const out = {};
      for (const [k, x] of Object.entries(v)) out[k] = jsonable(x);
      return out;
    }
    default:
      throw new Error(`unexpected ${typeof v} in a decoded message`);
  }
}

function hex(bytes) {
  return Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join(" ");
}

/** Schema id -> {name, reader}; checks every channel's encodings. */
function channelDecoders(file, header, schemasById, channelsById) {
  if (header.profile !== "ros2") fail(file, `header profile is ${JSON.stringify(header.profile)}, not "ros2"`);
  if (channelsById.size === 0) fail(file, "no channels");
  const readers = new Map();
  const text = new TextDecoder("utf-8", { fatal: true });
  for (const ch of channelsById.values()) {
    if (ch.messageEncoding !== "cdr")
      fail(file, `channel ${ch.id} ${ch.topic}: message encoding ${JSON.stringify(ch.messageEncoding)}, not "cdr"`);
    const schema = schemasById.get(ch.schemaId);
    if (schema == undefined) fail(file, `channel ${ch.id} ${ch.topic}: no schema (id ${ch.schemaId})`);
    if (schema.encoding !== "ros2msg")
      fail(file, `channel ${ch.id} ${ch.topic}: schema ${schema.name} encoding ${JSON.stringify(schema.encoding)}, not "ros2msg"`);
    if (!/^[A-Za-z0-9_]+\/msg\/[A-Za-z0-9_]+$/.test(schema.name))
      fail(file, `channel ${ch.id} ${ch.topic}: schema name ${JSON.stringify(schema.name)} is not pkg/msg/Type`);
    if (readers.has(schema.id)) continue;
    let definitions;
    try {
      definitions = parse(text.decode(schema.data), { ros2: true });
    } catch (err) {
      fail(file, `schema ${schema.id} ${schema.name}: @foxglove/rosmsg cannot parse it: ${err.message}`);
    }
    try {
      readers.set(schema.id, { name: schema.name, reader: new MessageReader(definitions) });
    } catch (err) {
      fail(file, `schema ${schema.id} ${schema.name}: MessageReader refuses it: ${err.message}`);
    }
  }
  return readers;
}

function decode(file, channelsById, decoders, msg) {
  const ch = channelsById.get(msg.channelId);
  if (ch == undefined) fail(file, `message with unknown channel id ${msg.channelId}`);
  const { name, reader } = decoders.get(ch.schemaId);
  const where = `${ch.topic} (${name}) message seq ${msg.sequence} at log_time ${msg.logTime}`;
  const d = msg.data;
  if (d.byteLength < 4) fail(file, `${where}: ${d.byteLength}-byte payload, no CDR header`);
  if (d[0] !== 0x00 || d[1] !== 0x01) fail(file, `${where}: CDR header ${hex(d.subarray(0, 4))}, not little-endian CDR (00 01)`);
  let value;
  try {
    value = reader.readMessage(d);
  } catch (err) {
    fail(file, `${where}: MessageReader failed: ${err.message}`);
  }
  const padding = d[3] & 0x03; // encapsulation options: padding bytes at the end
  const used = reader.lastReadByteLength();
  if (used + padding !== d.byteLength)
    fail(file, `${where}: decoder used ${used} of ${d.byteLength} bytes (announced padding ${padding}): schema and payload disagree`);
  return { ch, schema: name, value };
}

async function streamRead(file, decompressHandlers) {
  const r = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  r.append(await readFile(file));
  const out = { header: undefined, schemas: new Map(), channels: new Map(), messages: [], statistics: undefined, metadata: [], footer: false };
  for (let rec; (rec = r.nextRecord()) != undefined; ) {
    switch (rec.type) {
      case "Header": out.header = rec; break;
      case "Schema": out.schemas.set(rec.id, rec); break;
      case "Channel": out.channels.set(rec.id, rec); break;
      case "Message": out.messages.push(rec); break;
      case "Statistics": out.statistics = rec; break;
      case "Metadata": out.metadata.push(rec); break;
      case "Footer": out.footer = true; break;
      default: break;
    }
  }
  out.complete = r.done();
  out.bytesRemaining = r.bytesRemaining();
  return out;
}

function sameBytes(a, b) {
  if (a.byteLength !== b.byteLength) return false;
  for (let i = 0; i < a.byteLength; i++) if (a[i] !== b[i]) return false;
  return true;
}

async function readFileChecked(file, decompressHandlers) {
  const t0 = process.hrtime.bigint();
  // Indexed read, as Studio opens a finished file; fall back to streaming an unfinished one.
  let indexed, mode, why;
  const handle = await open(file, "r");
  try {
    try {
      indexed = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(handle), decompressHandlers });
      mode = "indexed";
    } catch (err) {
      why = err.message;
      mode = "streamed";
    }
    let header, schemas, channels, messages, statistics, metadata;
    const streamed = await streamRead(file, decompressHandlers).catch((err) => fail(file, `McapStreamReader: ${err.message}`));
    if (indexed) {
      header = indexed.header;
      schemas = indexed.schemasById;
      channels = indexed.channelsById;
      statistics = indexed.statistics;
      messages = [];
      try {
        for await (const m of indexed.readMessages({ validateCrcs: true })) messages.push(m);
      } catch (err) {
        fail(file, `McapIndexedReader.readMessages: ${err.message}`);
      }
      metadata = [];
      for await (const m of indexed.readMetadata()) metadata.push(m);
      // The streamed pass must hold the same messages: file order, stably sorted by log time,
      // is the indexed reader's order (ties broken by chunk offset, then offset in the chunk).
      if (!streamed.footer) fail(file, "indexed, yet the stream reader found no footer");
      const byTime = streamed.messages.map((m, i) => [m, i]).sort(([a, i], [b, j]) => (a.logTime < b.logTime ? -1 : a.logTime > b.logTime ? 1 : i - j)).map(([m]) => m);
      if (byTime.length !== messages.length)
        fail(file, `indexed reader gives ${messages.length} messages, stream reader ${byTime.length}`);
      for (let i = 0; i < messages.length; i++) {
        const a = messages[i], b = byTime[i];
        if (a.channelId !== b.channelId || a.logTime !== b.logTime || a.publishTime !== b.publishTime || a.sequence !== b.sequence || !sameBytes(a.data, b.data))
          fail(file, `message ${i} differs between the indexed and the stream reader (channel ${a.channelId}/${b.channelId}, log_time ${a.logTime}/${b.logTime})`);
      }
    } else {
      if (!streamed.header) fail(file, `not an MCAP file (${why})`);
      ({ header, schemas, channels, messages, statistics, metadata } = streamed);
    }
    if (header == undefined) fail(file, "no header record");
    const decoders = channelDecoders(file, header, schemas, channels);

    const counts = new Map([...channels.keys()].map((id) => [id, 0n]));
    const rows = [];
    let minT, maxT;
    for (const m of messages) {
      const { ch, schema, value } = decode(file, channels, decoders, m);
      counts.set(m.channelId, counts.get(m.channelId) + 1n);
      if (minT === undefined || m.logTime < minT) minT = m.logTime;
      if (maxT === undefined || m.logTime > maxT) maxT = m.logTime;
      rows.push({ topic: ch.topic, schema, log_time: m.logTime.toString(), publish_time: m.publishTime.toString(), sequence: m.sequence, value: jsonable(value) });
    }

    // Counts against the file's own statistics.
    if (statistics) {
      if (statistics.messageCount !== BigInt(messages.length))
        fail(file, `statistics say ${statistics.messageCount} messages, the reader decoded ${messages.length}`);
      if (statistics.channelCount !== channels.size) fail(file, `statistics say ${statistics.channelCount} channels, the file has ${channels.size}`);
      if (statistics.schemaCount !== schemas.size) fail(file, `statistics say ${statistics.schemaCount} schemas, the file has ${schemas.size}`);
      if (messages.length > 0 && (statistics.messageStartTime !== minT || statistics.messageEndTime !== maxT))
        fail(file, `statistics span ${statistics.messageStartTime}..${statistics.messageEndTime}, messages span ${minT}..${maxT}`);
      for (const [id, n] of counts) {
        const want = statistics.channelMessageCounts.get(id) ?? 0n;
        if (want !== n) fail(file, `${channels.get(id).topic}: statistics say ${want} messages, decoded ${n}`);
      }
      for (const id of statistics.channelMessageCounts.keys())
        if (!channels.has(id)) fail(file, `statistics count messages on channel ${id}, which the file does not have`);
    } else if (mode === "indexed") {
      fail(file, "indexed file without a Statistics record");
    }
    // And against the node's own tally, where the file has one.
    const published = metadata.find((m) => m.name === "flapwing.published");
    if (published) {
      const byTopic = new Map();
      for (const [id, n] of counts) byTopic.set(channels.get(id).topic, (byTopic.get(channels.get(id).topic) ?? 0n) + n);
      for (const [topic, text] of published.metadata) {
        if (BigInt(text) !== (byTopic.get(topic) ?? 0n))
          fail(file, `${topic}: flapwing.published says ${text} messages, decoded ${byTopic.get(topic) ?? 0n}`);
      }
      for (const topic of byTopic.keys())
        if (!published.metadata.has(topic)) fail(file, `${topic}: in the file but not in flapwing.published`);
    }
    const seconds = Number(process.hrtime.bigint() - t0) / 1e9;
    const unread = indexed ? 0 : streamed.bytesRemaining;
    return { file, mode, why, unread, footer: streamed.footer, rows, counts, channels, statistics, published: Boolean(published), seconds };
  } finally {
    await handle.close();
  }
}

async function main(argv) {
  let dump, quiet = false;
  const files = [];
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--dump") {
      dump = argv[++i];
      if (!dump) throw new CheckError("--dump needs a PATH");
    } else if (a.startsWith("--dump=")) dump = a.slice(7);
    else if (a === "--quiet") quiet = true;
    else if (a === "-h" || a === "--help") {
      console.log("usage: node decode_bags.mjs [--dump PATH] [--quiet] [FILE.mcap ...]  (default: ../../bags/*.mcap)");
      return 0;
    } else if (a.startsWith("--")) throw new CheckError(`unknown option ${a}`);
    else files.push(a);
  }
  if (files.length === 0) {
    const dir = path.resolve(HERE, "../../bags");
    for (const f of (await readdir(dir)).sort()) if (f.endsWith(".mcap")) files.push(path.join(dir, f));
    if (files.length === 0) throw new CheckError(`no *.mcap files in ${dir}`);
  }
  const decompressHandlers = await loadDecompressHandlers();
  const lines = [];
  let total = 0;
  for (const file of files) {
    const r = await readFileChecked(file, decompressHandlers);
    total += r.rows.length;
    if (dump) for (const row of r.rows) lines.push(JSON.stringify({ file: path.basename(file), ...row }));
    if (!quiet) {
      const how = r.mode === "indexed" ? "indexed + streamed, same bytes"
        : `streamed, not indexed (${r.why}); ${r.footer ? "footer found" : `unfinished: no footer, ${r.unread} bytes at the end unreadable`}`;
      const against = [r.statistics ? "= statistics" : "no statistics", r.published ? "= flapwing.published" : null].filter(Boolean).join(", ");
      console.log(`foxglove: ${path.basename(file)}: ${r.rows.length} messages on ${r.channels.size} topics decoded (${how}; counts ${against}) in ${r.seconds.toFixed(2)} s`);
    }
  }
  if (dump) await writeFile(dump, lines.length ? lines.join("\n") + "\n" : "");
  if (!quiet && files.length > 1) console.log(`foxglove: ${files.length} files, ${total} messages, all decoded`);
  return 0;
}

main(process.argv.slice(2)).then(
  (code) => process.exit(code),
  (err) => {
    if (err instanceof CheckError) console.error(`foxglove decode FAILED: ${err.message}`);
    else console.error(`foxglove decode FAILED: ${err.stack ?? err}`);
    process.exit(1);
  },
);
