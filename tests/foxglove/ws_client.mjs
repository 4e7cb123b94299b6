#!/usr/bin/env node
// A client of `flapwing replay --foxglove` built on Foxglove's own @foxglove/ws-protocol
// (FoxgloveClient over the `ws` WebSocket), decoding with @foxglove/rosmsg +
// @foxglove/rosmsg2-serialization as the Foxglove app does. Loopback only.
//
//   node ws_client.mjs check URL FILE.mcap [--subprotocol P]
//       connect offering P (default foxglove.websocket.v1, what ws-protocol clients offer),
//       subscribe to every channel in one request, read until the server closes; then check
//       the advertised channels against the recording (topic, encodings, schema name and
//       text), decode every message with the advertised schema and compare it with the
//       recording's message decoded with the file's schema (and the bytes and log times).
//       Prints one JSON line: {subprotocol, channels, messages, topics: {topic: count}}.
//   node ws_client.mjs churn URL N
//       N clients in a row: connect, subscribe to everything, take one message, close.
//       Prints {clients, messages, ms_per_client}.
//   node ws_client.mjs count URL SECONDS
//       subscribe to everything and count messages for SECONDS; prints {messages, topics}.
//   node ws_client.mjs stall URL SECONDS
//       subscribe to everything, then stop reading (the socket paused) for SECONDS, then close.
//
// Any failed check: a message on stderr and exit status 1.

import { isDeepStrictEqual } from "node:util";

import { FoxgloveClient, connect, die, readerFor as reader, recording, subscribeAll } from "./ws_common.mjs";

const utf8 = new TextDecoder("utf-8", { fatal: true });

function readerFor(_schemaName, text) {
  return reader(text);
}

async function check(url, file, subprotocol) {
  const rec = await recording(file);
  // What the node received is not played (src/bag/playlist.rs).
  const played = (topic) =>
    topic !== "/parameter_events" && !topic.endsWith("/command") && !topic.endsWith("/drive");
  const c = connect(url, subprotocol);
  await c.advertised;
  if (c.ws.protocol !== subprotocol) die(`negotiated ${JSON.stringify(c.ws.protocol)}, offered ${subprotocol}`);
  // Channels: exactly the played channels of the file, each with the file's schema.
  const fileChannels = [...rec.reader.channelsById.values()].filter((ch) => played(ch.topic));
  const byTopic = new Map([...c.channels.values()].map((ch) => [ch.topic, ch]));
  if (byTopic.size !== fileChannels.length)
    die(`advertised ${[...byTopic.keys()].join(" ")}; the recording plays ${fileChannels.map((c) => c.topic).join(" ")}`);
  const wsReaders = new Map();
  const fileReaders = new Map();
  for (const fch of fileChannels) {
    const ach = byTopic.get(fch.topic);
    const schema = rec.reader.schemasById.get(fch.schemaId);
    if (ach == undefined) die(`${fch.topic} not advertised`);
    if (ach.encoding !== fch.messageEncoding) die(`${fch.topic}: encoding ${ach.encoding}, file ${fch.messageEncoding}`);
    if (ach.schemaName !== schema.name) die(`${fch.topic}: schema ${ach.schemaName}, file ${schema.name}`);
    if (ach.schemaEncoding !== schema.encoding) die(`${fch.topic}: schema encoding ${ach.schemaEncoding}, file ${schema.encoding}`);
    if (ach.schema !== utf8.decode(schema.data)) die(`${fch.topic}: the advertised schema text differs from the file's`);
    wsReaders.set(ach.id, readerFor(ach.schemaName, ach.schema));
    fileReaders.set(fch.id, readerFor(schema.name, utf8.decode(schema.data)));
  }
  const got = [];
  c.client.on("message", ({ subscriptionId, timestamp, data }) => {
    const ch = c.bySub.get(subscriptionId);
    got.push({ ch, timestamp, data: new Uint8Array(data.buffer, data.byteOffset, data.byteLength).slice() });
  });
  subscribeAll(c);
  await c.closed;
  // Per topic, in order: log time, bytes, and the decoded values.
  const want = new Map();
  for (const m of rec.messages) {
    const ch = rec.reader.channelsById.get(m.channelId);
    if (!played(ch.topic)) continue;
    if (!want.has(ch.topic)) want.set(ch.topic, []);
    want.get(ch.topic).push(m);
  }
  const have = new Map();
  for (const g of got) {
    if (!have.has(g.ch.topic)) have.set(g.ch.topic, []);
    have.get(g.ch.topic).push(g);
  }
  const topics = {};
  let compared = 0;
  for (const [topic, list] of want) {
    const mine = have.get(topic) ?? [];
    if (mine.length !== list.length) die(`${topic}: received ${mine.length} messages, the recording has ${list.length}`);
    for (let i = 0; i < list.length; i++) {
      const w = list[i], g = mine[i];
      if (g.timestamp !== w.logTime) die(`${topic} message ${i}: log time ${g.timestamp}, recorded ${w.logTime}`);
      const a = wsReaders.get(g.ch.id).readMessage(g.data);
      const b = fileReaders.get(w.channelId).readMessage(w.data);
      if (!isDeepStrictEqual(a, b)) die(`${topic} message ${i}: decoded values differ`);
      if (Buffer.compare(Buffer.from(g.data), Buffer.from(w.data)) !== 0) die(`${topic} message ${i}: bytes differ`);
      compared++;
    }
    topics[topic] = list.length;
  }
  // The scene, where the recording has one, as Foxglove's 3D panel reads it.
  const scene = have.get("/flapwing/scene");
  if (scene) {
    const last = wsReaders.get(scene[0].ch.id).readMessage(scene[scene.length - 1].data);
    const ids = last.entities.map((e) => e.id).join(",");
    if (ids !== "planform,force,tip_path") die(`scene entities ${ids}`);
    if (last.entities[0].triangles[0].points.length % 3 !== 0) die("planform is not a triangle list");
    if (last.entities[2].lines[0].points.length < 50) die("tip path has fewer than 50 points");
  }
  console.log(JSON.stringify({ subprotocol: c.ws.protocol, channels: byTopic.size, messages: compared, topics }));
}

async function churn(url, n) {
  const t0 = Date.now();
  let messages = 0;
  for (let i = 0; i < n; i++) {
    const c = connect(url, i % 2 ? "foxglove.sdk.v1" : FoxgloveClient.SUPPORTED_SUBPROTOCOL);
    await c.advertised;
    const one = new Promise((resolve) => c.client.on("message", resolve));
    subscribeAll(c);
    const got = await Promise.race([one, new Promise((r) => setTimeout(() => r(undefined), 20000))]);
    if (got == undefined) die(`client ${i}: no message within 20 s`);
    messages++;
    c.client.close();
    await c.closed;
  }
  console.log(JSON.stringify({ clients: n, messages, ms_per_client: (Date.now() - t0) / n }));
}

async function count(url, seconds) {
  const c = connect(url, "foxglove.sdk.v1");
  await c.advertised;
  const topics = {};
  let messages = 0;
  c.client.on("message", ({ subscriptionId }) => {
    const t = c.bySub.get(subscriptionId).topic;
    topics[t] = (topics[t] ?? 0) + 1;
    messages++;
  });
  subscribeAll(c);
  await Promise.race([c.closed, new Promise((r) => setTimeout(r, seconds * 1000))]);
  c.client.close();
  console.log(JSON.stringify({ messages, topics }));
}

async function stall(url, seconds) {
  const c = connect(url, "foxglove.sdk.v1");
  await c.advertised;
  subscribeAll(c);
  c.ws._socket.pause(); // stop reading: the kernel buffers fill, then the server's queue
  await new Promise((r) => setTimeout(r, seconds * 1000));
  c.ws.terminate();
  console.log(JSON.stringify({ stalled_s: seconds }));
}

const [mode, url, arg, ...rest] = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = rest.indexOf(name);
  return i >= 0 ? rest[i + 1] : dflt;
};
try {
  if (mode === "check") await check(url, arg, opt("--subprotocol", FoxgloveClient.SUPPORTED_SUBPROTOCOL));
  else if (mode === "churn") await churn(url, Number(arg));
  else if (mode === "count") await count(url, Number(arg));
  else if (mode === "stall") await stall(url, Number(arg));
  else die(`usage: ws_client.mjs check|churn|count|stall URL ...`);
  process.exit(0);
} catch (e) {
  die(e.stack ?? String(e));
}
