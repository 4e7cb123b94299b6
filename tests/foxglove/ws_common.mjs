// What the WebSocket clients of tests/foxglove share: a FoxgloveClient (@foxglove/ws-protocol)
// on a `ws` socket, subscribing, decoding with the advertised ros2msg schema
// (@foxglove/rosmsg + @foxglove/rosmsg2-serialization, as the Foxglove app does), and values
// made printable as JSON; a recording read with @mcap/core.

import { readFile } from "node:fs/promises";

import { McapIndexedReader } from "@mcap/core";
import { loadDecompressHandlers } from "@mcap/support";
import { parse } from "@foxglove/rosmsg";
import { MessageReader, MessageWriter } from "@foxglove/rosmsg2-serialization";
import wsProtocol from "@foxglove/ws-protocol";
import WebSocket from "ws";

export const { FoxgloveClient } = wsProtocol;

export function die(what) {
  console.error(`ws client: ${what}`);
  process.exit(1);
}

/** A FoxgloveClient on a `ws` socket offering `subprotocol`, with its advertised channels. */
export function connect(url, subprotocol) {
  const ws = new WebSocket(url, [subprotocol]);
  const client = new FoxgloveClient({ ws });
  const channels = new Map();
  const services = new Map();
  let serverInfo;
  const advertised = new Promise((resolve, reject) => {
    client.on("serverInfo", (info) => (serverInfo = info));
    client.on("advertise", (list) => {
      for (const c of list) channels.set(c.id, c);
      resolve();
    });
    client.on("advertiseServices", (list) => {
      for (const s of list) services.set(s.name, s);
    });
    client.on("error", (e) => reject(e instanceof Error ? e : new Error(String(e))));
    ws.on("unexpected-response", (_req, res) => reject(new Error(`handshake refused: HTTP ${res.statusCode}`)));
  });
  const closed = new Promise((resolve) => client.on("close", resolve));
  return { ws, client, channels, services, advertised, closed, info: () => serverInfo };
}

/** Subscribes to every channel in ONE request (so that none misses the first messages). */
export function subscribeAll(c) {
  const subs = [...c.channels.values()].map((ch, i) => ({ id: i + 1, channelId: ch.id }));
  c.bySub = new Map(subs.map((s) => [s.id, c.channels.get(s.channelId)]));
  c.ws.send(JSON.stringify({ op: "subscribe", subscriptions: subs }));
}

/** Subscribes to the channels of `topics` in one request; their subscription ids in c.bySub. */
export function subscribeTopics(c, topics) {
  const chans = [...c.channels.values()].filter((ch) => topics.includes(ch.topic));
  const missing = topics.filter((t) => !chans.some((ch) => ch.topic === t));
  if (missing.length) die(`not advertised: ${missing.join(" ")}`);
  const subs = chans.map((ch, i) => ({ id: i + 1, channelId: ch.id }));
  c.bySub = new Map(subs.map((s) => [s.id, c.channels.get(s.channelId)]));
  c.ws.send(JSON.stringify({ op: "subscribe", subscriptions: subs }));
}

export function readerFor(text) {
  return new MessageReader(parse(text, { ros2: true }));
}

export function writerFor(text) {
  return new MessageWriter(parse(text, { ros2: true }));
}

/** A decoded message as plain JSON: 64-bit integers (BigInt) as numbers when exact. */
export function plain(v) {
  if (typeof v === "bigint") return Number.isSafeInteger(Number(v)) ? Number(v) : v.toString();
  if (Array.isArray(v) || ArrayBuffer.isView(v)) return Array.from(v, plain);
  if (v !== null && typeof v === "object") {
    const out = {};
    for (const [k, x] of Object.entries(v)) out[k] = plain(x);
    return out;
  }
  if (typeof v === "number" && !Number.isFinite(v)) return String(v);
  return v;
}

/** Prints `obj` as one JSON line, resolved once written (a pipe takes it in pieces, and the
 * process exits right after). */
export function emit(obj) {
  return new Promise((resolve) => process.stdout.write(JSON.stringify(obj) + "\n", resolve));
}

export function bytesOf(data) {
  return new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice();
}

/** Every message of an MCAP file, and its reader (channels, schemas). */
export async function recording(file) {
  const data = await readFile(file);
  const r = await McapIndexedReader.Initialize({
    readable: { size: async () => BigInt(data.byteLength), read: async (o, n) => data.subarray(Number(o), Number(o + n)) },
    decompressHandlers: await loadDecompressHandlers(),
  });
  const messages = [];
  for await (const m of r.readMessages()) messages.push(m);
  return { reader: r, messages };
}

