// What a Machinery client does with node-opcua: find the device under Objects/Machines, read its
// MachineIdentification, run a skill once and read its past transitions back by HistoryRead of
// events (on the skill and on the Server object), and follow an alarm from the Server object:
// raised by the device's own method, acknowledged with Acknowledge, cleared by the device's
// Reset method, confirmed with Confirm.
//
//   node conventions.mjs opc.tcp://127.0.0.1:4840/ --device Station --method SetError --reset Reset --skill Count
//
// Prints one JSON object of what it saw as its last stdout line (the pytest test judges it).

import opcua from "node-opcua-client";
import { NS0_NAMESPACE_ARRAY, NS0_OBJECTS, NS0_SERVER, child, children, inSession, plainClient, readValue, run, subscribe } from "./common.mjs";

const { AttributeIds, ContentFilterElement, DataType, FilterOperator, HistoryReadRequest, LiteralOperand, ReadEventDetails,
  TimestampsToReturn, Variant, constructEventFilter, resolveNodeId } = opcua;

const MACHINERY_URI = "http://opcfoundation.org/UA/Machinery/";
const DI_URI = "http://opcfoundation.org/UA/DI/";
const TYPES_URI = "urn:opcua-skills:types";
const ORGANIZES = "ns=0;i=35";
const ACKNOWLEDGE = "ns=0;i=9111";
const CONFIRM = "ns=0;i=9113";
const ALARM_CONDITION_TYPE = "ns=0;i=2915";
const COMPLETED = 131072; // StateCur values (the wire contract: one bit per state)
const IDLE = 16;
const HISTORY_FIELDS = ["EventId", "SourceName", "Time", "Message", "FromState", "ToState", "Transition"];
const FIELDS = ["EventId", "EventType", "SourceName", "ConditionName", "Severity", "Message", "Retain",
  "ActiveState.Id", "AckedState.Id", "ConfirmedState.Id", "ConditionId"];

function parseArgs(argv) {
  const opts = { endpoint: null, device: "Station", method: "SetError", reset: "Reset", skill: "Count" };
  for (let i = 0; i < argv.length; i++) {
    if (argv[i] === "--device") opts.device = argv[++i];
    else if (argv[i] === "--method") opts.method = argv[++i];
    else if (argv[i] === "--reset") opts.reset = argv[++i];
    else if (argv[i] === "--skill") opts.skill = argv[++i];
    else opts.endpoint = argv[i];
  }
  return opts;
}

const plain = (v) => {
  if (v === null || v === undefined) return null;
  if (v instanceof Date) return v.toISOString();
  if (Buffer.isBuffer(v)) return v.toString("hex");
  if (typeof v === "object" && "text" in v) return v.text;
  if (typeof v === "object" && "toString" in v && v.constructor && v.constructor.name === "NodeId") return v.toString();
  return v;
};

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const out = { ok: false };
  const client = plainClient();
  return inSession(client, opts.endpoint, out, async (session, track) => {
    const nsArray = await readValue(session, NS0_NAMESPACE_ARRAY);
    const m = nsArray.indexOf(MACHINERY_URI);
    const di = nsArray.indexOf(DI_URI);
    const t = nsArray.indexOf(TYPES_URI);
    const d = nsArray.indexOf(`urn:opcua-skills:${opts.device}`);

    // -- Objects/Machines -> the device, and its identification --------------------------------
    const machines = await child(session, NS0_OBJECTS, m, "Machines");
    const organized = await children(session, machines, ORGANIZES);
    out.machines = organized.map((r) => r.browseName.name);
    const machine = organized.find((r) => r.browseName.name === opts.device).nodeId.toString();
    const ident = await child(session, machine, di, "Identification");
    out.identification = {};
    for (const name of ["Manufacturer", "Model", "SerialNumber", "ProductInstanceUri"]) {
      out.identification[name] = plain(await readValue(session, await child(session, ident, di, name)));
    }
    const itemState = await child(session, await child(session, machine, m, "MachineryItemState"), 0, "CurrentState");
    out.item_state = plain(await readValue(session, itemState));

    // -- past transitions of a skill, by HistoryRead of events ---------------------------------------
    const skill = await child(session, await child(session, machine, t, "Skills"), d, opts.skill);
    const stateCur = await child(session, skill, t, "StateCur");
    const readState = () => readValue(session, stateCur);
    const waitState = async (want, what) => {
      for (let i = 0; i < 500; i++) {
        if (await readState() === want) return;
        await new Promise((r) => setTimeout(r, 10));
      }
      throw new Error(`timed out waiting for ${what}`);
    };
    const before = new Date(Date.now() - 1000);
    const start = await session.call({ objectId: skill, methodId: await child(session, skill, 0, "Start"), inputArguments: [] });
    if (start.statusCode.name !== "Good") throw new Error(`Start: ${start.statusCode.name}`);
    await waitState(COMPLETED, `${opts.skill} Completed`);
    await session.call({ objectId: skill, methodId: await child(session, skill, 0, "Reset"), inputArguments: [] });
    await waitState(IDLE, `${opts.skill} Idle after Reset`);
    const readEvents = async (nodeId) => {
      const response = await session.historyRead(new HistoryReadRequest({
        historyReadDetails: new ReadEventDetails({ startTime: before, endTime: new Date(Date.now() + 1000),
          numValuesPerNode: 0, filter: constructEventFilter(HISTORY_FIELDS) }),
        timestampsToReturn: TimestampsToReturn.Both, releaseContinuationPoints: false,
        nodesToRead: [{ nodeId }] }));
      const result = response.results[0];
      const rows = ((result.historyData && result.historyData.events) || []).map((fieldList) => {
        const row = {};
        HISTORY_FIELDS.forEach((name, i) => { row[name] = plain(fieldList.eventFields[i] ? fieldList.eventFields[i].value : null); });
        return row;
      });
      return { status: result.statusCode.name, rows };
    };
    out.history_skill = await readEvents(skill);
    out.history_server = await readEvents(NS0_SERVER);

    // -- an alarm from the Server object, as alarm views ask for them: OfType AlarmConditionType --
    // (Part 4 7.7.3: the type and its subtypes; the Station's Fault is an OffNormalAlarmType)
    const subscription = track(await subscribe(session));
    const events = [];
    const waiters = [];
    out.not_alarms = 0;
    const ofAlarms = new ContentFilterElement({ filterOperator: FilterOperator.OfType, filterOperands: [
      new LiteralOperand({ value: new Variant({ dataType: DataType.NodeId, value: resolveNodeId(ALARM_CONDITION_TYPE) }) })] });
    const item = await subscription.monitor({ nodeId: NS0_SERVER, attributeId: AttributeIds.EventNotifier },
      { samplingInterval: 0, discardOldest: false, queueSize: 100, filter: constructEventFilter(FIELDS, ofAlarms) },
      TimestampsToReturn.Both);
    item.on("changed", (fields) => {
      const ev = { raw: {} };
      FIELDS.forEach((name, i) => { ev[name] = plain(fields[i] ? fields[i].value : null); ev.raw[name] = fields[i]; });
      if (ev.ConditionName === null) { out.not_alarms += 1; return; } // the where clause lets none through
      events.push(ev);
      for (const w of waiters.splice(0)) if (!w(ev)) waiters.push(w);
    });
    const next = (test, what) => new Promise((resolve, reject) => {
      const seen = events.find(test);
      if (seen) { events.splice(events.indexOf(seen), 1); resolve(seen); return; }
      const timer = setTimeout(() => reject(new Error(`timed out waiting for ${what}`)), 5000);
      waiters.push((ev) => { if (!test(ev)) return false; clearTimeout(timer); events.splice(events.indexOf(ev), 1); resolve(ev); return true; });
    });
    const methods = await child(session, machine, t, "Methods");
    const setFault = await child(session, methods, d, opts.method);
    const resetMethod = await child(session, methods, d, opts.reset);
    const callFault = (value) => session.call({ objectId: methods, methodId: setFault,
      inputArguments: [new Variant({ dataType: DataType.Boolean, value })] });
    const ackCall = (methodId, ev, comment) => session.call({ objectId: ev.ConditionId, methodId,
      inputArguments: [ev.raw.EventId, new Variant({ dataType: DataType.LocalizedText, value: { text: comment } })] });
    const summary = (ev) => ({ SourceName: ev.SourceName, ConditionName: ev.ConditionName, Severity: ev.Severity,
      Message: ev.Message, Retain: ev.Retain, Active: ev["ActiveState.Id"], Acked: ev["AckedState.Id"],
      Confirmed: ev["ConfirmedState.Id"] });

    const run = await session.call({ objectId: skill, methodId: await child(session, skill, 0, "Start"), inputArguments: [] });
    if (run.statusCode.name !== "Good") throw new Error(`Start: ${run.statusCode.name}`);  // its transitions are no alarms
    await waitState(COMPLETED, `${opts.skill} Completed again`);
    await session.call({ objectId: skill, methodId: await child(session, skill, 0, "Reset"), inputArguments: [] });
    await waitState(IDLE, `${opts.skill} Idle again`);
    await callFault(true);
    const raised = await next((ev) => ev["ActiveState.Id"] === true, "the alarm raised");
    out.raised = summary(raised);
    out.acknowledge = (await ackCall(ACKNOWLEDGE, raised, "seen by node-opcua")).statusCode.name;
    out.acked = summary(await next((ev) => ev["AckedState.Id"] === true, "the alarm acknowledged"));
    out.reset = (await session.call({ objectId: methods, methodId: resetMethod, inputArguments: [] })).statusCode.name;
    const cleared = await next((ev) => ev["ActiveState.Id"] === false, "the alarm cleared after Reset");
    out.cleared = summary(cleared);
    out.confirm = (await ackCall(CONFIRM, cleared, "done")).statusCode.name;
    out.confirmed = summary(await next((ev) => ev["ConfirmedState.Id"] === true, "the alarm confirmed"));
    out.ok = true;
  });
}

run(main);
