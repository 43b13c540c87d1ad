// Secure-mode interop of an opcua-skills device server with node-opcua (issue 7, item 2).
//
//   OPCUA_PASSWORD=... node secure.mjs opc.tcp://127.0.0.1:N/ --pki DIR --cert C.pem --key K.pem
//       [--user NAME] [--policy Basic256Sha256] [--mode SignAndEncrypt] [--device Station]
//
// Connects signed and encrypted with its own certificate (made by the test and trusted by the
// server) and accepts the server only when its certificate is in DIR/trusted/certs. Logs in as
// NAME (anonymous without --user), then tries what an Observer must not do: call Count.Start,
// write Move's Target and Count's CommandOp. Prints one JSON object of the status codes and of
// StateCur before and after as its last stdout line; exit 0 when it got that far.

import opcua from "node-opcua-client";
import {
  NS0_NAMESPACE_ARRAY, NS0_OBJECTS, browsePath, closeQuietly, parseArgs as parseOptions, readValue, run, secureClient,
  writeValue,
} from "./common.mjs";

const { DataType, MessageSecurityMode, UserTokenType } = opcua;

const parseArgs = (argv) => parseOptions(argv, { pki: null, cert: null, key: null, user: null,
  policy: "Basic256Sha256", mode: "SignAndEncrypt", device: "Station", appUri: "urn:opcua-skills:node-interop" },
  ["pki", "cert", "key"], "secure.mjs <endpoint> --pki D --cert C --key K");

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const out = { stack: "node-opcua-client", user: o.user, policy: o.policy, mode: o.mode };
  const client = await secureClient(o, {
    securityMode: MessageSecurityMode[o.mode], connectionStrategy: { maxRetry: 0, initialDelay: 100, maxDelay: 200 },
  });
  let session = null;
  try {
    await client.connect(o.endpoint);
    out.channel = true;
    const identity = o.user
      ? { type: UserTokenType.UserName, userName: o.user, password: process.env.OPCUA_PASSWORD || "" }
      : { type: UserTokenType.Anonymous };
    try {
      session = await client.createSession(identity);
    } catch (err) {
      out.session_error = String(err.message || err);
      return out;
    }
    out.session = true;
    const nsArray = await readValue(session, NS0_NAMESPACE_ARRAY);
    const t = nsArray.indexOf("urn:opcua-skills:types");
    const d = nsArray.indexOf(`urn:opcua-skills:${o.device}`);
    const device = await browsePath(session, NS0_OBJECTS, [[d, o.device]]);
    const count = await browsePath(session, device, [[t, "Skills"], [d, "Count"]]);
    const move = await browsePath(session, device, [[t, "Skills"], [d, "Move"]]);
    const stateCur = await browsePath(session, count, [[t, "StateCur"]]);
    const target = await browsePath(session, move, [[t, "ParameterSet"], [d, "Target"]]);
    const commandOp = await browsePath(session, count, [[t, "CommandOp"]]);
    const start = await browsePath(session, count, [[0, "Start"]]);
    const reset = await browsePath(session, count, [[0, "Reset"]]);
    const read = (nodeId) => readValue(session, nodeId);
    out.state_before = await read(stateCur);
    out.target_before = await read(target);
    out.start = (await session.call({ objectId: count, methodId: start, inputArguments: [] })).statusCode.name;
    out.write_target = (await writeValue(session, target, DataType.Double, 55.5)).name;
    out.write_command_op = (await writeValue(session, commandOp, DataType.UInt32, 4)).name;
    await new Promise((r) => setTimeout(r, 200));
    out.state_after = await read(stateCur);
    out.target_after = await read(target);
    if (out.start === "Good") {
      out.reset = (await session.call({ objectId: count, methodId: reset, inputArguments: [] })).statusCode.name;
    }
  } catch (err) {
    out.error = String(err.message || err);
  } finally {
    await closeQuietly(client, session);
  }
  return out;
}

run(main);
