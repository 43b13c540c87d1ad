// node-opcua's secure reconnect against an opcua-skills device server (a session moving channels).
//
//   OPCUA_PASSWORD=... node reconnect.mjs opc.tcp://127.0.0.1:N/ --pki DIR --cert C.pem --key K.pem
//       --user NAME --node NODEID [--policy Basic256Sha256] [--value 77.5]
//
// Connects signed and encrypted (as secure.mjs), logs in as NAME, subscribes to NODEID and prints
// {"ready": true, "token": <hex of the session's authentication token>, "session": <id>} once the
// first value has come. Whoever runs it then breaks the connection; node-opcua opens a new secure
// channel and re-activates its session there (or, if that is refused, makes a new session and
// transfers its subscription). After that it prints {"reconnected": true}, waits for NODEID to
// change to --value, and prints as its last line one JSON object: whether the session is the very
// one it had (same id), the subscription's values after the reconnect, and a read's status.

import opcua from "node-opcua-client";
import { closeQuietly, parseArgs as parseOptions, run, secureClient } from "./common.mjs";

const { AttributeIds, ClientSubscription, MessageSecurityMode, TimestampsToReturn, UserTokenType } = opcua;

const parseArgs = (argv) => parseOptions(argv, { pki: null, cert: null, key: null, user: null, node: null,
  policy: "Basic256Sha256", value: 77.5, appUri: "urn:opcua-skills:node-interop" }, ["pki", "cert", "key", "user", "node"],
  "reconnect.mjs <endpoint> --pki D --cert C --key K --user U --node N");

const print = (obj) => console.log(JSON.stringify(obj));
const within = (ms, what, promise) => Promise.race([promise,
  new Promise((_, reject) => setTimeout(() => reject(new Error(`timed out: ${what}`)), ms))]);

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const out = { stack: "node-opcua-client", user: o.user };
  const client = await secureClient(o, {
    securityMode: MessageSecurityMode.SignAndEncrypt, connectionStrategy: { maxRetry: 50, initialDelay: 100, maxDelay: 300 },
    keepSessionAlive: false,
  });
  let session = null;
  try {
    await client.connect(o.endpoint);
    session = await client.createSession({ type: UserTokenType.UserName, userName: o.user,
      password: process.env.OPCUA_PASSWORD || "" });
    const firstId = session.sessionId.toString();
    const subscription = await ClientSubscription.create(session, { requestedPublishingInterval: 50,
      requestedLifetimeCount: 1000, requestedMaxKeepAliveCount: 20, publishingEnabled: true });
    const values = [];
    let changed = null;
    const reached = new Promise((resolve) => { changed = resolve; });
    const item = await subscription.monitor({ nodeId: o.node, attributeId: AttributeIds.Value },
      { samplingInterval: 0, queueSize: 10, discardOldest: true }, TimestampsToReturn.Both);
    let first = null;
    const started = new Promise((resolve) => { first = resolve; });
    item.on("changed", (dv) => {
      values.push(dv.value.value);
      first();
      if (dv.value.value === o.value) changed();
    });
    await within(5000, "first value", started);
    const restored = new Promise((resolve) => client.once("after_reconnection", resolve));
    const repaired = new Promise((resolve) => session.once("session_restored", resolve));
    let lost = false;
    client.on("connection_lost", () => { lost = true; });
    print({ ready: true, session: firstId, token: Buffer.from(session.authenticationToken.value).toString("hex") });
    await within(20000, "reconnection", restored);
    await within(10000, "session repair", repaired);
    out.connection_lost = lost;
    out.same_session = session.sessionId.toString() === firstId;
    values.length = 0;
    print({ reconnected: true });
    await within(8000, `value ${o.value} after the reconnect`, reached);
    out.values_after = values.slice();
    out.read = (await session.read({ nodeId: o.node, attributeId: AttributeIds.Value })).statusCode.name;
    await subscription.terminate();
  } catch (err) {
    out.error = String(err.message || err);
  } finally {
    await closeQuietly(client, session);
  }
  return out;
}

run(main);
