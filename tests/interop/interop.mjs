// Interop check of an opcua-skills device server with node-opcua (a third-party OPC UA stack).
//
//   node interop.mjs opc.tcp://127.0.0.1:4840/ [--device Station] [--skill Move] [--target 42.5]
//
// Connects without security, resolves our namespaces from the NamespaceArray, browses by browse
// names only (Objects -> <Device> -> Skills -> <Skill>), and drives the skill the way a Part 10
// client does (write ParameterSet, call Start/Halt/Reset without arguments), watching StateCur,
// ExecutionState/CurrentState and the transition events on the Server object by subscription.
// Then it makes calls the skill must refuse. It prints one JSON object of what it saw as its
// last stdout line; it exits 0 when it got that far (the pytest test judges the content).

import opcua from "node-opcua-client";
import {
  NS0_NAMESPACE_ARRAY, NS0_OBJECTS, NS0_SERVER, browsePath, inSession, plainClient, readValue, run, subscribe, writeValue,
} from "./common.mjs";

const { AttributeIds, DataType, TimestampsToReturn, Variant, constructEventFilter } = opcua;

const TYPES_URI = "urn:opcua-skills:types";
const STATES = { Idle: 16, Execute: 64, Stopped: 4, Completed: 131072 };
const EVENT_FIELDS = ["EventType", "SourceName", "FromState", "ToState", "Transition", "IntermediateResult",
  "Time"];

function parseArgs(argv) {
  const opts = { endpoint: null, device: "Station", skill: "Move", target: 42.5, timeout: 10000 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === "--device") opts.device = argv[++i];
    else if (a === "--skill") opts.skill = argv[++i];
    else if (a === "--target") opts.target = Number(argv[++i]);
    else if (a === "--timeout") opts.timeout = Number(argv[++i]) * 1000;
    else if (!opts.endpoint) opts.endpoint = a;
    else throw new Error(`unexpected argument ${a}`);
  }
  if (!opts.endpoint) throw new Error("usage: node interop.mjs <endpoint> [--device D] [--skill S] [--target T]");
  return opts;
}

const text = (lt) => (lt && typeof lt === "object" && "text" in lt ? lt.text : lt ?? null);
const statusName = (sc) => (sc ? sc.name : null);

/** Values seen by subscription, and promises resolved when one arrives that satisfies a test. */
class Watch {
  constructor() { this.items = []; this.waiters = []; }
  push(item) {
    this.items.push(item);
    this.waiters = this.waiters.filter((w) => {
      if (w.test(item)) { clearTimeout(w.timer); w.resolve(item); return false; }
      return true;
    });
  }
  /** The first item from index `from` on that passes `test`; rejects after `ms`. */
  wait(test, what, ms, from = 0) {
    const seen = this.items.slice(from).find(test);
    if (seen) return Promise.resolve(seen);
    return new Promise((resolve, reject) => {
      const w = { test, resolve };
      w.timer = setTimeout(() => {
        this.waiters = this.waiters.filter((x) => x !== w);
        reject(new Error(`timed out waiting for ${what}`));
      }, ms);
      this.waiters.push(w);
    });
  }
}

async function call(session, objectId, methodId, inputArguments = []) {
  const result = await session.call({ objectId, methodId, inputArguments });
  return statusName(result.statusCode);
}

// the call's status and each argument's own result (Part 4 5.11.2)
async function callResults(session, objectId, methodId, inputArguments) {
  const result = await session.call({ objectId, methodId, inputArguments });
  return [statusName(result.statusCode), ...(result.inputArgumentResults || []).map(statusName)];
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const out = { endpoint: opts.endpoint, device: opts.device, skill: opts.skill, stack: "node-opcua-client" };
  const client = plainClient({ requestedSessionTimeout: 60000 });
  return inSession(client, opts.endpoint, out, async (session, track) => {
    out.connected = true;

    // -- namespaces, by URI ---------------------------------------------------------------------
    const nsArray = await readValue(session, NS0_NAMESPACE_ARRAY);
    const instanceUri = `urn:opcua-skills:${opts.device}`;
    const typesNs = nsArray.indexOf(TYPES_URI);
    const instanceNs = nsArray.indexOf(instanceUri);
    out.namespaces = { types: typesNs, instance: instanceNs, array: nsArray };
    if (typesNs < 0 || instanceNs < 0) throw new Error(`namespaces missing from ${JSON.stringify(nsArray)}`);

    // -- browse by browse names only -----------------------------------------------------------
    const device = await browsePath(session, NS0_OBJECTS, [[instanceNs, opts.device]]);
    const skill = await browsePath(session, device, [[typesNs, "Skills"], [instanceNs, opts.skill]]);
    const n = {
      device, skill,
      target: await browsePath(session, skill, [[typesNs, "ParameterSet"], [instanceNs, "Target"]]),
      duration: await browsePath(session, skill, [[typesNs, "ParameterSet"], [instanceNs, "Duration"]]),
      stateCur: await browsePath(session, skill, [[typesNs, "StateCur"]]),
      execState: await browsePath(session, skill, [[typesNs, "ExecutionState"], [0, "CurrentState"]]),
      currentState: await browsePath(session, skill, [[0, "CurrentState"]]),
      result: await browsePath(session, skill, [[typesNs, "Result"]]),
      start: await browsePath(session, skill, [[0, "Start"]]),
      halt: await browsePath(session, skill, [[0, "Halt"]]),
      reset: await browsePath(session, skill, [[0, "Reset"]]),
    };
    out.nodes = n;

    // -- subscriptions: StateCur, ExecutionState/CurrentState, events on the Server object ------
    const subscription = track(await subscribe(session, { maxNotificationsPerPublish: 0, priority: 10 }));
    const stateCur = new Watch();
    const execState = new Watch();
    const events = new Watch();
    const monitor = async (nodeId, watch, map) => {
      const item = await subscription.monitor({ nodeId, attributeId: AttributeIds.Value },
        { samplingInterval: 0, discardOldest: false, queueSize: 100 }, TimestampsToReturn.Both);
      item.on("changed", (dv) => watch.push(map(dv.value.value)));
      return item;
    };
    await monitor(n.stateCur, stateCur, (v) => v);
    await monitor(n.execState, execState, text);
    const eventItem = await subscription.monitor({ nodeId: NS0_SERVER, attributeId: AttributeIds.EventNotifier },
      { samplingInterval: 0, discardOldest: false, queueSize: 1000, filter: constructEventFilter(EVENT_FIELDS) },
      TimestampsToReturn.Both);
    eventItem.on("changed", (fields) => {
      const ev = {};
      EVENT_FIELDS.forEach((name, i) => {
        const v = fields[i] ? fields[i].value : null;
        if (v instanceof Date) ev[name] = v.toISOString();
        else if (v && typeof v === "object" && "text" in v) ev[name] = v.text;
        else ev[name] = v && v.toString ? v.toString() : v;
      });
      if (ev.SourceName === `${opts.device}.${opts.skill}`) events.push(ev);
    });
    await stateCur.wait((v) => v === STATES.Idle, "initial StateCur Idle", opts.timeout);
    out.initial_state_cur = stateCur.items[stateCur.items.length - 1];

    // -- Part 10 cycle: write ParameterSet, Start() without arguments, Completed, Reset(), Idle ---
    const wr = await writeValue(session, n.target, DataType.Double, opts.target);
    out.write_target = statusName(wr);
    const wd = await writeValue(session, n.duration, DataType.Double, 0.0);
    out.write_duration = statusName(wd);
    let mark = stateCur.items.length;
    let evMark = events.items.length;
    out.start = await call(session, n.skill, n.start);
    await stateCur.wait((v) => v === STATES.Completed, "StateCur Completed", opts.timeout, mark);
    out.completed_state_cur = STATES.Completed;
    out.exec_state_completed = (await execState.wait((v) => v === "Completed", "ExecutionState Completed",
      opts.timeout)) === "Completed";
    const completedEvent = await events.wait((e) => e.ToState === "Completed", "event ToState Completed",
      opts.timeout, evMark);
    out.completed_event = completedEvent;
    out.start_events = events.items.slice(evMark).map((e) => `${e.FromState}->${e.ToState}`);
    out.result_after_start = await readValue(session, n.result);

    mark = stateCur.items.length;
    evMark = events.items.length;
    out.reset = await call(session, n.skill, n.reset);
    await stateCur.wait((v) => v === STATES.Idle, "StateCur Idle after Reset", opts.timeout, mark);
    out.idle_after_reset = true;
    out.reset_event = await events.wait((e) => e.ToState === "Idle", "event ToState Idle", opts.timeout, evMark);

    // -- halt: a longer run, Halt() while it executes, Stopped, Reset(), Idle -------------------
    await writeValue(session, n.target, DataType.Double, opts.target / 2);
    await writeValue(session, n.duration, DataType.Double, 30.0);
    mark = stateCur.items.length;
    const halt = { start: await call(session, n.skill, n.start) };
    await stateCur.wait((v) => v === STATES.Execute, "StateCur Execute", opts.timeout, mark);
    halt.halt = await call(session, n.skill, n.halt);
    await stateCur.wait((v) => v === STATES.Stopped, "StateCur Stopped after Halt", opts.timeout, mark);
    halt.stopped = true;
    halt.result = await readValue(session, n.result);
    halt.reset = await call(session, n.skill, n.reset);
    await stateCur.wait((v) => v === STATES.Idle, "StateCur Idle after halt and Reset", opts.timeout, mark);
    halt.idle = true;
    await writeValue(session, n.duration, DataType.Double, 0.0);
    out.halt = halt;

    // -- calls the skill must refuse; the state stays Idle -------------------------------------
    out.bad_calls = {
      reset_while_idle: await call(session, n.skill, n.reset),
      start_string_argument: await callResults(session, n.skill, n.start,
        [new Variant({ dataType: DataType.String, value: "far away" })]),
      start_out_of_range: await callResults(session, n.skill, n.start,
        [new Variant({ dataType: DataType.Double, value: 1000.0 })]),
      start_too_many: await call(session, n.skill, n.start,
        [1.0, 1.0, 1.0].map((value) => new Variant({ dataType: DataType.Double, value }))),
    };
    out.state_cur_after_bad_calls = await readValue(session, n.stateCur);
    out.events_seen = events.items.length;
    out.ok = true;
  });
}

run(main);
