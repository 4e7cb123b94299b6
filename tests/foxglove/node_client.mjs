#!/usr/bin/env node
// A client of `flapwing node --foxglove` built on Foxglove's own @foxglove/ws-protocol
// (FoxgloveClient over the `ws` WebSocket), decoding and encoding with @foxglove/rosmsg2-serialization
// from the schemas the server advertises, as the Foxglove app does. It drives the protocol and
// reports what came back; tests/interop/test_foxglove_node.py judges. Loopback only.
//
//   node node_client.mjs channels URL FILE.mcap...
//       The advertised channels against the recordings' (every topic but /parameter_events:
//       encodings, schema name and text), the capabilities and services; then subscribes to
//       everything for 1.5 s and decodes what comes. Prints
//       {subprotocol, capabilities, services, channels: {topic: schemaName}, received: {topic: n}}.
//   node node_client.mjs session URL STEPS.json
//       Runs STEPS in order and prints one JSON object of everything it saw:
//       {events: [{t, kind, ...}]} with t in ms since the start; kinds: status, removeStatus,
//       parameterValues, message (watched topics only: topic, log_time, msg decoded),
//       serviceResponse, serviceFailure, sent (each step, when sent). Steps:
//         {"op": "watch", "topics": [...]}              subscribe (one request)
//         {"op": "params", "names": [...]}              getParameters; waits for the answer
//         {"op": "set", "name": N, "value": V, "typed": true|false, "js_nan": false}
//             setParameters with an id; waits for its parameterValues (typed: the float64
//             hint; js_nan: the value is JavaScript's NaN, which JSON sends as null: the
//             server refuses the message, so it waits for a status instead)
//         {"op": "publish", "encoding": "json"|"cdr", "msg": {...}}
//             advertise /flapwing/command once per encoding (schema of the server's channel),
//             then send the message
//         {"op": "call", "service": "/flapwing/reset"}  a JSON service call; waits for the answer
//         {"op": "wait", "s": SECONDS}
//         {"op": "until", "topic": T, "count": N, "s": MAX}   until N more messages on T
//
// Any failed step (a timeout, a refused handshake): a message on stderr and exit status 1.

import { readFile } from "node:fs/promises";

import { FoxgloveClient, bytesOf, connect, die, emit, plain, readerFor, recording, subscribeAll, subscribeTopics, writerFor } from "./ws_common.mjs";

const utf8 = new TextDecoder("utf-8", { fatal: true });

async function channels(url, files) {
  // Each topic of the recordings (a file holds a channel only once it has a message), with the
  // schema of the first file that has it; they must all agree.
  const want = new Map();
  for (const file of files) {
    const rec = await recording(file);
    for (const ch of rec.reader.channelsById.values()) {
      if (ch.topic === "/parameter_events") continue;
      const schema = rec.reader.schemasById.get(ch.schemaId);
      const have = want.get(ch.topic);
      if (have && (have.schema.name !== schema.name || utf8.decode(have.schema.data) !== utf8.decode(schema.data)))
        die(`${ch.topic}: the recordings disagree on its schema`);
      if (!have) want.set(ch.topic, { ch, schema });
    }
  }
  const c = connect(url, FoxgloveClient.SUPPORTED_SUBPROTOCOL);
  await c.advertised;
  const byTopic = new Map([...c.channels.values()].map((ch) => [ch.topic, ch]));
  const extra = [...byTopic.keys()].filter((t) => !want.has(t));
  if (extra.length) die(`advertised beyond the recordings' topics: ${extra.join(" ")}`);
  const readers = new Map();
  const out = {};
  for (const { ch: fch, schema } of want.values()) {
    const ach = byTopic.get(fch.topic);
    if (ach == undefined) die(`${fch.topic} not advertised`);
    if (ach.encoding !== fch.messageEncoding) die(`${fch.topic}: encoding ${ach.encoding}, recording ${fch.messageEncoding}`);
    if (ach.schemaName !== schema.name) die(`${fch.topic}: schema ${ach.schemaName}, recording ${schema.name}`);
    if (ach.schemaEncoding !== schema.encoding) die(`${fch.topic}: schema encoding ${ach.schemaEncoding}, recording ${schema.encoding}`);
    if (ach.schema !== utf8.decode(schema.data)) die(`${fch.topic}: the advertised schema text differs from the recording's`);
    readers.set(ach.id, readerFor(ach.schema));
    out[ach.topic] = ach.schemaName;
  }
  const received = {};
  c.client.on("message", ({ subscriptionId, data }) => {
    const ch = c.bySub.get(subscriptionId);
    readers.get(ch.id).readMessage(bytesOf(data)); // throws on bytes the schema does not read
    received[ch.topic] = (received[ch.topic] ?? 0) + 1;
  });
  subscribeAll(c);
  await new Promise((r) => setTimeout(r, 1500));
  c.client.close();
  await emit({
    subprotocol: c.ws.protocol,
    capabilities: c.info()?.capabilities ?? [],
    services: [...c.services.values()].map((s) => ({ name: s.name, type: s.type })),
    channels: out,
    received,
  });
}

async function session(url, stepsFile) {
  const steps = JSON.parse(await readFile(stepsFile, "utf8"));
  const c = connect(url, "foxglove.sdk.v1");
  await c.advertised;
  const t0 = performance.now();
  const now = () => performance.now() - t0;
  const events = [];
  const waiters = [];
  const note = (e) => {
    events.push({ t: now(), ...e });
    for (const w of [...waiters]) if (w.match(e)) {
      waiters.splice(waiters.indexOf(w), 1);
      w.resolve(e);
    }
  };
  const expect = (match, seconds, what) =>
    new Promise((resolve) => {
      const w = { match, resolve };
      waiters.push(w);
      setTimeout(() => {
        if (waiters.includes(w)) die(`no ${what} within ${seconds} s; events: ${JSON.stringify(events.slice(-20))}`);
      }, seconds * 1000);
    });
  const byTopic = new Map([...c.channels.values()].map((ch) => [ch.topic, ch]));
  const readers = new Map([...c.channels.values()].map((ch) => [ch.id, readerFor(ch.schema)]));
  c.bySub = new Map();
  c.client.on("status", (s) => note({ kind: "status", level: s.level, message: s.message, id: s.id }));
  c.client.on("removeStatus", (s) => note({ kind: "removeStatus", ids: s.statusIds }));
  c.client.on("parameterValues", (p) => note({ kind: "parameterValues", id: p.id, parameters: plain(p.parameters) }));
  c.client.on("serviceCallResponse", (r) =>
    note({ kind: "serviceResponse", callId: r.callId, encoding: r.encoding, response: JSON.parse(utf8.decode(bytesOf(r.data))) }));
  c.client.on("serviceCallFailure", (r) => note({ kind: "serviceFailure", callId: r.callId, message: r.message }));
  c.client.on("message", ({ subscriptionId, timestamp, data }) => {
    const ch = c.bySub.get(subscriptionId);
    if (!ch) return;
    note({ kind: "message", topic: ch.topic, log_time: plain(timestamp), msg: plain(readers.get(ch.id).readMessage(bytesOf(data))) });
  });
  const commandChannels = new Map();
  let nextId = 0;
  for (const step of steps) {
    const id = `s${nextId++}`;
    if (step.op === "watch") {
      subscribeTopics(c, step.topics);
      note({ kind: "sent", op: "watch", topics: step.topics });
    } else if (step.op === "params") {
      const answer = expect((e) => e.kind === "parameterValues" && e.id === id, 10, `answer to getParameters ${id}`);
      c.client.getParameters(step.names ?? [], id);
      note({ kind: "sent", op: "params", id });
      await answer;
    } else if (step.op === "set") {
      const value = step.js_nan ? NaN : step.value;
      const p = { name: step.name, value };
      if (step.typed) p.type = "float64";
      // The SDK refuses a message it cannot read (NaN arrives as null) with a status, no answer.
      const answer = step.js_nan
        ? expect((e) => e.kind === "status", 10, `status after setParameters ${id}`)
        : expect((e) => e.kind === "parameterValues" && e.id === id, 10, `answer to setParameters ${id}`);
      c.client.setParameters([p], id);
      note({ kind: "sent", op: "set", id, name: step.name, value: String(value) });
      await answer;
    } else if (step.op === "publish") {
      const cmd = byTopic.get("/flapwing/command");
      if (!cmd) die("/flapwing/command not advertised");
      if (!commandChannels.has(step.encoding)) {
        commandChannels.set(step.encoding, c.client.advertise({
          topic: cmd.topic, encoding: step.encoding, schemaName: cmd.schemaName,
          schemaEncoding: "ros2msg", schema: cmd.schema,
        }));
      }
      const data = step.encoding === "cdr" ? writerFor(cmd.schema).writeMessage(step.msg) : new TextEncoder().encode(JSON.stringify(step.msg));
      c.client.sendMessage(commandChannels.get(step.encoding), data);
      note({ kind: "sent", op: "publish", encoding: step.encoding });
    } else if (step.op === "call") {
      const service = c.services.get(step.service);
      if (!service) die(`service ${step.service} not advertised (${[...c.services.keys()].join(" ")})`);
      const callId = nextId;
      const answer = expect((e) => (e.kind === "serviceResponse" || e.kind === "serviceFailure") && e.callId === callId, 10, `answer to ${step.service}`);
      c.client.sendServiceCallRequest({ serviceId: service.id, callId, encoding: "json", data: new DataView(new TextEncoder().encode("{}").buffer) });
      note({ kind: "sent", op: "call", service: step.service, callId });
      await answer;
    } else if (step.op === "wait") {
      await new Promise((r) => setTimeout(r, step.s * 1000));
    } else if (step.op === "until") {
      let left = step.count;
      if (left > 0) await expect((e) => e.kind === "message" && e.topic === step.topic && --left === 0, step.s, `${step.count} messages on ${step.topic}`);
    } else {
      die(`unknown step ${JSON.stringify(step)}`);
    }
  }
  c.client.close();
  await emit({ events });
}

const [mode, url, arg] = process.argv.slice(2);
try {
  if (mode === "channels") await channels(url, process.argv.slice(4));
  else if (mode === "session") await session(url, arg);
  else die("usage: node_client.mjs channels|session URL ...");
  process.exit(0);
} catch (e) {
  die(e.stack ?? String(e));
}
