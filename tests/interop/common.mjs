// What the node-opcua scripts of this folder share: browsing by browse names, reading a value,
// a client without security, a started subscription, and the end of a script (one JSON object
// as the last stdout line, exit 0 when the script got that far).

import opcua from "node-opcua-client";
import { OPCUACertificateManager } from "node-opcua-certificate-manager";

const {
  AttributeIds, BrowseDirection, ClientSubscription, MessageSecurityMode, OPCUAClient, SecurityPolicy, Variant,
} = opcua;

export const NS0_SERVER = "ns=0;i=2253";
export const NS0_OBJECTS = "ns=0;i=85";
export const NS0_NAMESPACE_ARRAY = "ns=0;i=2255";
export const HIERARCHICAL = "ns=0;i=33";

/** The forward references of `nodeId` of `referenceTypeId` or a subtype; throws on a bad browse. */
export async function children(session, nodeId, referenceTypeId = HIERARCHICAL) {
  const result = await session.browse({ nodeId, referenceTypeId, includeSubtypes: true,
    browseDirection: BrowseDirection.Forward, nodeClassMask: 0, resultMask: 63 });
  if (!result.statusCode.isGood()) throw new Error(`browse ${nodeId}: ${result.statusCode.name}`);
  return result.references || [];
}

/** The node id of the child `ns:name` of `nodeId`; throws naming the children there are. */
export async function child(session, nodeId, ns, name) {
  const refs = await children(session, nodeId);
  const ref = refs.find((r) => r.browseName.name === name && r.browseName.namespaceIndex === ns);
  if (!ref) {
    const names = refs.map((r) => r.browseName.toString()).join(", ");
    throw new Error(`no child ${ns}:${name} under ${nodeId} (children: ${names})`);
  }
  return ref.nodeId.toString();
}

/** The node id at the end of `steps` ([ns, name] pairs) from `start`. */
export async function browsePath(session, start, steps) {
  let nodeId = start;
  for (const [ns, name] of steps) nodeId = await child(session, nodeId, ns, name);
  return nodeId;
}

/** The value of the Value attribute of `nodeId`. */
export async function readValue(session, nodeId) {
  return (await session.read({ nodeId, attributeId: AttributeIds.Value })).value.value;
}

/** Write `value` as `dataType` (a DataType) to the Value attribute of `nodeId`; the StatusCode. */
export async function writeValue(session, nodeId, dataType, value) {
  return session.write({ nodeId, attributeId: AttributeIds.Value, value: { value: new Variant({ dataType, value }) } });
}

/** A client without security that retries connecting twice; `options` adds to or overrides. */
export function plainClient(options = {}) {
  return OPCUAClient.create({ applicationName: "opcua-skills-interop",
    securityMode: MessageSecurityMode.None, securityPolicy: SecurityPolicy.None, endpointMustExist: false,
    connectionStrategy: { maxRetry: 2, initialDelay: 200, maxDelay: 1000 }, ...options });
}

/** A subscription publishing every 20 ms, once the server created it; `options` adds to or overrides. */
export async function subscribe(session, options = {}) {
  const subscription = ClientSubscription.create(session, { requestedPublishingInterval: 20,
    requestedLifetimeCount: 600, requestedMaxKeepAliveCount: 20, publishingEnabled: true, ...options });
  await new Promise((resolve, reject) => {
    subscription.once("started", resolve);
    subscription.once("internal_error", reject);
  });
  return subscription;
}

/** Connect `client` to `endpoint`, open a session and run `body(session, track)` (`track(s)` returns
 * the subscription `s`, to be terminated at the end); a throw sets `out.ok = false` and
 * `out.error`. Then terminate, close, disconnect (a failure there goes to `out.disconnect_error`)
 * and resolve to `out`. */
export async function inSession(client, endpoint, out, body) {
  let session = null;
  const subscriptions = [];
  try {
    await client.connect(endpoint);
    session = await client.createSession();
    await body(session, (subscription) => { subscriptions.push(subscription); return subscription; });
  } catch (err) {
    out.ok = false;
    out.error = String(err && err.stack ? err.stack : err);
  } finally {
    try {
      for (const subscription of subscriptions) await subscription.terminate();
      if (session) await session.close();
      await client.disconnect();
    } catch (err) {
      out.disconnect_error = String(err);
    }
  }
  return out;
}

/** A client for a secure channel with the script's own certificate (`o.cert`, `o.key`), accepting
 * only a server whose certificate is in `o.pki`/trusted; `options` (securityMode,
 * connectionStrategy, ...) go on top of the shared ones. */
export async function secureClient(o, options) {
  const clientCertificateManager = new OPCUACertificateManager({ rootFolder: o.pki, automaticallyAcceptUnknownCertificate: false });
  await clientCertificateManager.initialize();
  return OPCUAClient.create({
    applicationName: "opcua-skills-node-interop", applicationUri: o.appUri, securityPolicy: SecurityPolicy[o.policy],
    certificateFile: o.cert, privateKeyFile: o.key, clientCertificateManager, endpointMustExist: false,
    requestedSessionTimeout: 60000, ...options,
  });
}

/** Close `session` (if any) and disconnect `client`, ignoring what fails: the end of a script
 * whose result is already in its output object. */
export async function closeQuietly(client, session) {
  if (session) await session.close().catch(() => {});
  await client.disconnect().catch(() => {});
}

/** Run `main` (it resolves to the JSON object to print), print it as the last stdout line and exit
 * 0; if it throws, print `{ok: false, error}` (and the error on stderr) and exit 1. */
export function run(main) {
  main().then((out) => {
    process.stdout.write(`${JSON.stringify(out)}\n`);
    process.exit(0);
  }, (err) => {
    const error = String(err && err.stack ? err.stack : err);
    process.stderr.write(`${error}\n`);
    process.stdout.write(`${JSON.stringify({ ok: false, error })}\n`);
    process.exit(1);
  });
}

/** The command line of a script: the endpoint, then `--name value` options. `defaults` names the
 * options (`appUri` is `--app-uri`) and their types (a number default makes a number); every name
 * in `required`, and the endpoint, must be given, else `usage` is thrown. */
export function parseArgs(argv, defaults, required, usage) {
  const o = { endpoint: null, ...defaults };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a.startsWith("--")) {
      const key = a.slice(2).replace(/-([a-z])/g, (_, c) => c.toUpperCase());
      if (!(key in defaults)) throw new Error(`unknown option ${a}`);
      const value = argv[++i];
      o[key] = typeof defaults[key] === "number" ? Number(value) : value;
    } else if (!o.endpoint) o.endpoint = a;
    else throw new Error(`unexpected argument ${a}`);
  }
  if (!o.endpoint || required.some((k) => !o[k])) throw new Error(`usage: ${usage}`);
  return o;
}
