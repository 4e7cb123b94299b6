#!/usr/bin/env node
// Writes the ROS 2 `.msg` text of foxglove_msgs/SceneUpdate and of every foxglove_msgs type it
// depends on into data/ros2msg/foxglove_msgs/, with Foxglove's own generator
// (@foxglove/schemas, the version package-lock.json pins: the generator that makes the
// foxglove_msgs ROS package). The files are committed; this script says where they came from.
//
//   tests/foxglove/run.sh --install-only && node tests/foxglove/gen_foxglove_msgs.mjs

import { mkdir, writeFile } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";

import { foxgloveMessageSchemas, generateRosMsg, generateRosMsgDefinition } from "@foxglove/schemas/internal.js";

const HERE = path.dirname(fileURLToPath(import.meta.url));
const OUT = path.join(HERE, "..", "..", "data", "ros2msg", "foxglove_msgs");
const ROOTS = ["SceneUpdate"];

/** The foxglove_msgs types `schema` refers to (not the ROS ones it maps to, nor time/duration). */
function* foxgloveDependencies(schema) {
  for (const field of schema.fields) {
    if (field.type.type !== "nested") continue;
    const dep = field.type.schema;
    if (dep.name === "Timestamp" || dep.name === "Duration" || dep.rosEquivalent != undefined) continue;
    yield dep;
    yield* foxgloveDependencies(dep);
  }
}

const wanted = new Map();
for (const name of ROOTS) {
  const root = foxgloveMessageSchemas[name];
  wanted.set(root.name, root);
  for (const dep of foxgloveDependencies(root)) wanted.set(dep.name, dep);
}
await mkdir(OUT, { recursive: true });
for (const [name, schema] of [...wanted].sort()) {
  const text = generateRosMsg(generateRosMsgDefinition(schema, { rosVersion: 2 }), { rosVersion: 2 });
  await writeFile(path.join(OUT, `${name}.msg`), text);
  console.log(`foxglove_msgs/${name}`);
}
