"""Alarms & Conditions (Part 9) declared in a device file: the Station's ``Fault`` alarm
(``when: Error``) seen by an ordinary client subscribed to events on the Server object - raised
and cleared by the device's state, acknowledged and confirmed (journalled with the caller), and
re-sent by ConditionRefresh."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, Node, ua

from opcua_skills.model import SpecError, load_device
from opcua_skills.server import DeviceServer, ServerHost
from opcua_skills.server.journal import read_journal
from opcua_skills.statemachine import Command

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"

pytestmark = pytest.mark.asyncio(loop_scope="module")

I = ua.ObjectIds  # noqa: E741
S = ua.StatusCodes


class Events:
    def __init__(self) -> None:
        self.queue: asyncio.Queue[Any] = asyncio.Queue()

    def event_notification(self, event: Any) -> None:
        self.queue.put_nowait(event)

    async def next(self, event_type: int | None = None) -> Any:
        while True:
            event = await asyncio.wait_for(self.queue.get(), 5)
            if event_type is None or event.EventType == ua.NodeId(event_type):
                return event


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def alarms(client: Client) -> AsyncIterator[tuple[Events, Any]]:
    events = Events()
    sub = await client.create_subscription(20, events)
    await sub.subscribe_events(client.nodes.server, ua.NodeId(I.OffNormalAlarmType))
    yield events, sub
    await sub.delete()


async def set_error(client: Client, value: bool) -> None:
    d = await client.get_namespace_index("urn:opcua-skills:Station")
    t = await client.get_namespace_index("urn:opcua-skills:types")
    methods = await client.nodes.objects.get_child([f"{d}:Station", f"{t}:Methods"])
    await methods.call_method(f"{d}:SetError", ua.Variant(value, ua.VariantType.Boolean))


async def fault_node(client: Client) -> Node:
    d = await client.get_namespace_index("urn:opcua-skills:Station")
    return await client.nodes.objects.get_child([f"{d}:Station", f"{d}:Fault"])


async def ack(client: Client, method: int, condition: Node, event_id: bytes, comment: str = "") -> None:
    await condition.call_method(ua.NodeId(method), ua.Variant(event_id, ua.VariantType.ByteString),
                                ua.Variant(ua.LocalizedText(comment), ua.VariantType.LocalizedText))


async def test_a_device_alarm_is_an_off_normal_alarm_with_has_condition(client: Client) -> None:
    fault = await fault_node(client)
    assert await fault.read_type_definition() == ua.NodeId(I.OffNormalAlarmType)
    device = await fault.get_parent()
    conditions = await device.get_referenced_nodes(I.HasCondition)
    assert fault.nodeid in [c.nodeid for c in conditions]
    assert await (await fault.get_child(["0:ActiveState", "0:Id"])).read_value() is False
    assert await (await fault.get_child("0:Retain")).read_value() is False
    assert await (await fault.get_child("0:Severity")).read_value() == 700


async def test_the_alarm_is_raised_acknowledged_confirmed_and_cleared(
        client: Client, station: DeviceServer, alarms: tuple[Events, Any]) -> None:
    events, _sub = alarms
    fault = await fault_node(client)
    await set_error(client, True)
    raised = await events.next(I.OffNormalAlarmType)
    assert (raised.SourceName, raised.ConditionName, raised.Severity) == ("Station", "Fault", 700)
    assert raised.Message.Text == "The station reports an error"
    assert raised.SourceNode == station.nodes.root
    assert getattr(raised, "ActiveState/Id") is True and getattr(raised, "AckedState/Id") is False
    assert getattr(raised, "ConfirmedState/Id") is False and raised.Retain is True
    assert await (await fault.get_child(["0:ActiveState", "0:Id"])).read_value() is True
    with pytest.raises(ua.uaerrors.BadEventIdUnknown):
        await ack(client, I.AcknowledgeableConditionType_Acknowledge, fault, b"not-this-one")
    with pytest.raises(ua.uaerrors.BadInvalidState):  # confirm only what was acknowledged
        await ack(client, I.AcknowledgeableConditionType_Confirm, fault, raised.EventId)
    await ack(client, I.AcknowledgeableConditionType_Acknowledge, fault, raised.EventId, "seen it")
    acked = await events.next(I.OffNormalAlarmType)
    assert getattr(acked, "AckedState/Id") is True and getattr(acked, "ActiveState/Id") is True
    assert acked.Comment.Text == "seen it" and acked.EventId != raised.EventId
    with pytest.raises(ua.uaerrors.BadConditionBranchAlreadyAcked):
        await ack(client, I.AcknowledgeableConditionType_Acknowledge, fault, acked.EventId)
    await set_error(client, False)
    cleared = await events.next(I.OffNormalAlarmType)
    assert getattr(cleared, "ActiveState/Id") is False and cleared.Retain is True  # not confirmed yet
    await ack(client, I.AcknowledgeableConditionType_Confirm, fault, cleared.EventId)
    confirmed = await events.next(I.OffNormalAlarmType)
    assert getattr(confirmed, "ConfirmedState/Id") is True and confirmed.Retain is False
    assert station.journal is not None
    lines = [line.entry for line in read_journal(station.journal.path)
             if line.entry and line.entry.get("event") == "alarm"]
    assert [(e["alarm"], e["action"]) for e in lines[-4:]] == [
        ("Fault", "raised"), ("Fault", "acknowledged"), ("Fault", "cleared"), ("Fault", "confirmed")]
    assert lines[-3]["user"] == "anonymous" and lines[-3]["comment"] == "seen it"


async def test_condition_refresh_into_another_clients_subscription_is_refused(
        client: Client, station: DeviceServer) -> None:
    """asyncua refreshed whatever subscription id it was given, so a client could make the server
    push every retained alarm into another client's subscription."""
    async with Client(station.endpoint) as other:
        theirs = await other.create_subscription(100, Events())
        condition_type = client.get_node(ua.NodeId(I.ConditionType))
        with pytest.raises(ua.UaStatusCodeError) as info:
            await condition_type.call_method(ua.NodeId(I.ConditionType_ConditionRefresh),
                                             ua.Variant(theirs.subscription_id, ua.VariantType.UInt32))
        assert info.value.code == ua.StatusCodes.BadSubscriptionIdInvalid
        await theirs.delete()


async def test_condition_refresh_resends_retained_alarms_between_start_and_end(
        client: Client, alarms: tuple[Events, Any]) -> None:
    events, sub = alarms
    refresh_events = Events()
    refresh_sub = await client.create_subscription(20, refresh_events)
    await refresh_sub.subscribe_events(client.nodes.server, ua.NodeId(I.BaseEventType))
    await set_error(client, True)
    raised = await events.next(I.OffNormalAlarmType)
    while (await refresh_events.next()).EventType != ua.NodeId(I.OffNormalAlarmType):
        pass
    condition_type = client.get_node(ua.NodeId(I.ConditionType))
    await condition_type.call_method(ua.NodeId(I.ConditionType_ConditionRefresh),
                                     ua.Variant(refresh_sub.subscription_id, ua.VariantType.UInt32))
    seen = [await refresh_events.next() for _ in range(3)]
    assert [e.EventType for e in seen] == [ua.NodeId(I.RefreshStartEventType), ua.NodeId(I.OffNormalAlarmType),
                                           ua.NodeId(I.RefreshEndEventType)]
    assert seen[1].EventId == raised.EventId and seen[1].SourceName == "Station"
    assert events.queue.empty()  # the other subscription did not ask
    await refresh_sub.delete()
    fault = await fault_node(client)
    await set_error(client, False)
    cleared = await events.next(I.OffNormalAlarmType)
    await ack(client, I.AcknowledgeableConditionType_Acknowledge, fault, cleared.EventId)
    acked = await events.next(I.OffNormalAlarmType)
    await ack(client, I.AcknowledgeableConditionType_Confirm, fault, acked.EventId)
    assert (await events.next(I.OffNormalAlarmType)).Retain is False


async def test_an_alarm_reading_an_unknown_name_is_refused_with_its_line(tmp_path: Any) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("device: Bad\nstate:\n  Error: {type: Boolean}\nalarms:\n"
                   "  Fault: {when: \"Eror\", message: Fault}\n", encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_device(bad)
    assert "alarm Fault" in str(info.value) and ":5" in str(info.value)


async def test_a_device_stopped_on_a_shared_server_leaves_acknowledge_refresh_and_history(tmp_path: Any) -> None:
    """Acknowledge, Confirm, ConditionRefresh and the event history are served once per server for
    every device it hosts; a device that stopped stayed in them (its alarms acknowledged and
    refreshed, its journal read) while the server went on serving the others."""
    spec = load_device(DEVICES / "station.yaml")
    host = ServerHost("Shared")
    a = DeviceServer(spec.model_copy(update={"device": "StationA"}), shared=host, journal=tmp_path / "a.jsonl")
    b = DeviceServer(spec.model_copy(update={"device": "StationB"}), shared=host, journal=tmp_path / "b.jsonl")
    await a.start()
    await b.start()
    await host.start()
    try:
        for device in (a, b):
            device.state.set("Error", True)
            await device.skills["Count"].command(Command.START)
        async with asyncio.timeout(5):
            while not (a.alarms.alarms["Fault"].event_id and b.alarms.alarms["Fault"].event_id):
                await asyncio.sleep(0.01)
        b_fault, b_event = b.alarms.alarms["Fault"].node.nodeid, b.alarms.alarms["Fault"].event_id
        await b.stop()
        async with Client(host.endpoint) as client:
            with pytest.raises(ua.uaerrors.BadNodeIdUnknown):  # no longer B's to acknowledge
                await ack(client, I.AcknowledgeableConditionType_Acknowledge, client.get_node(b_fault), b_event)
            events = Events()
            sub = await client.create_subscription(20, events)
            await sub.subscribe_events(client.nodes.server, ua.NodeId(I.BaseEventType))
            condition_type = client.get_node(ua.NodeId(I.ConditionType))
            await condition_type.call_method(ua.NodeId(I.ConditionType_ConditionRefresh),
                                             ua.Variant(sub.subscription_id, ua.VariantType.UInt32))
            await events.next(I.RefreshStartEventType)
            refreshed = []
            while (event := await events.next()).EventType != ua.NodeId(I.RefreshEndEventType):
                refreshed.append(event.SourceName)
            assert refreshed == ["StationA"]  # only A's alarm
            history = await client.nodes.server.read_event_history(None, None, 0)
            assert {e.SourceName for e in history} == {"StationA.Count"}
            await sub.delete()
    finally:
        await a.stop()
        await host.stop()
