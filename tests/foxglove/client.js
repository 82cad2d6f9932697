// The official Foxglove WebSocket client (@foxglove/ws-protocol) against a hilo
// monitor's live view. Run by tests/foxglove_live.rs:
//
//   node client.js ws://127.0.0.1:PORT SECONDS /state,/torque,/telemetry,/tf,/scene
//
// Connects (retrying while the server is not up yet), subscribes to the given topics,
// decodes every message with the schema its channel advertised (JSON channels: parsed
// and checked against the JSON Schema's properties; protobuf channels: decoded with the
// advertised FileDescriptorSet) and prints one JSON line per message:
// {"topic", "log_time" (ns, as a string), "schema", "msg"}, after a first line
// {"event": "subscribed"} once every topic is subscribed. Ends when the server
// closes the connection or after SECONDS; exit 1 on any decoding error.
"use strict";

const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const [url, seconds, topicList] = process.argv.slice(2);
if (!url || !seconds || !topicList) {
  console.error("usage: node client.js WS_URL SECONDS TOPIC[,TOPIC…]");
  process.exit(2);
}
const wanted = new Set(topicList.split(","));
const deadline = Date.now() + Number(seconds) * 1000;

function fail(msg) {
  console.error(`client.js: ${msg}`);
  process.exit(1);
}

// A decoder from what a channel advertises.
function decoderFor(channel) {
  if (channel.encoding === "json") {
    const schema = JSON.parse(channel.schema);
    const props = new Set(Object.keys(schema.properties || {}));
    const text = new TextDecoder();
    return (bytes) => {
      const msg = JSON.parse(text.decode(bytes));
      for (const k of Object.keys(msg)) {
        if (!props.has(k)) fail(`${channel.topic}: field ${k} is not in schema ${channel.schemaName}`);
      }
      for (const k of props) {
        if (!(k in msg)) fail(`${channel.topic}: schema field ${k} is missing from a message`);
      }
      return msg;
    };
  }
  if (channel.encoding === "protobuf") {
    const set = descriptor.FileDescriptorSet.decode(Buffer.from(channel.schema, "base64"));
    const type = protobuf.Root.fromDescriptor(set).lookupType(channel.schemaName);
    return (bytes) =>
      type.toObject(type.decode(bytes), { longs: Number, enums: String, defaults: true });
  }
  fail(`${channel.topic}: unexpected encoding ${channel.encoding}`);
}

function connect() {
  // The Rust SDK's server names the v1 protocol `foxglove.sdk.v1` (the same messages
  // as the client's `foxglove.websocket.v1`); it refuses a handshake without it.
  const client = new FoxgloveClient({
    ws: new WebSocket(url, ["foxglove.sdk.v1", FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
  const subs = new Map(); // subscription id → {topic, schema, decode}
  let opened = false;
  let announced = false;
  client.on("open", () => {
    opened = true;
  });
  client.on("advertise", (channels) => {
    for (const ch of channels) {
      if (!wanted.has(ch.topic)) continue;
      const decode = decoderFor(ch);
      subs.set(client.subscribe(ch.id), { topic: ch.topic, schema: ch.schemaName, decode });
    }
    // Once every wanted topic is subscribed, say so (the test starts the loop then).
    if (!announced && [...wanted].every((t) => [...subs.values()].some((s) => s.topic === t))) {
      announced = true;
      process.stdout.write(JSON.stringify({ event: "subscribed" }) + "\n");
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const sub = subs.get(subscriptionId);
    if (!sub) return;
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    let msg;
    try {
      msg = sub.decode(bytes);
    } catch (e) {
      fail(`${sub.topic}: cannot decode with ${sub.schema}: ${e.message}`);
    }
    process.stdout.write(
      JSON.stringify({ topic: sub.topic, log_time: timestamp.toString(), schema: sub.schema, msg }) + "\n",
    );
  });
  client.on("error", () => {});
  client.on("close", () => {
    if (!opened && Date.now() < deadline) {
      setTimeout(connect, 100); // not listening yet
    } else {
      process.exit(0);
    }
  });
}

setTimeout(() => process.exit(0), Number(seconds) * 1000).unref();
connect();
