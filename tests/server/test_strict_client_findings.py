"""What a strict, independent OPC UA client found in our address space, each finding pinned.

1. ConditionVariableType and its instances are scalars (ValueRank -1), not "one or more dimensions".
2. A call refused for its arguments follows Part 4 5.11.2: BadInvalidArgument with the offending
   argument's own code, BadTooManyArguments, BadArgumentsMissing; an integer is widened to a
   Double only when exact (the one documented leniency).
3. ProgramStateMachineType's mandatory properties, AvailableStates/AvailableTransitions and
   LastTransition before the first run have values; BuildInfo names us.
4. A transition is one event: the skill and the Server object report the same EventId and Time.
5. Queued Publish requests are answered (BadNoSubscription) once the last subscription is gone.
6. LastRefusal is empty before any refusal and reads ``<StatusCode>: <reason>`` for calls and writes.
7. A subscription publishing at once (interval 0) outlives a burst of more changed items than its
   LifetimeCount between two Publish requests (asyncua expired it, then recursed).
"""

from __future__ import annotations

import asyncio
import logging
from typing import Any
from xml.etree import ElementTree

import pytest
from asyncua import Client, Node, ua

from opcua_skills.client.connection import subscription_parameters
from opcua_skills.server import DeviceServer
from opcua_skills.server.typemodel import NODESET_PATH, harmonized_transitions, state_node_id
from opcua_skills.statemachine import State

pytestmark = pytest.mark.asyncio(loop_scope="module")

S = ua.StatusCodes
IDLE, COMPLETED = 16, 131072


async def ns(client: Client) -> tuple[int, int]:
    return (await client.get_namespace_index("urn:opcua-skills:types"),
            await client.get_namespace_index("urn:opcua-skills:Station"))


async def skill(client: Client, name: str = "Move") -> Node:
    t, d = await ns(client)
    return await client.nodes.objects.get_child([f"{d}:Station", f"{t}:Skills", f"{d}:{name}"])


async def call(client: Client, obj: Node, method: Node, *args: ua.Variant) -> ua.CallMethodResult:
    """The whole CallMethodResult (``Node.call_method`` raises on the status and drops the rest)."""
    request = ua.CallMethodRequest(ObjectId=obj.nodeid, MethodId=method.nodeid, InputArguments=list(args))
    return (await client.uaclient.call([request]))[0]


async def state_cur(client: Client, move: Node) -> int:
    t, _ = await ns(client)
    return int(await (await move.get_child(f"{t}:StateCur")).read_value())


async def wait_state(client: Client, move: Node, code: int) -> None:
    for _ in range(500):
        if await state_cur(client, move) == code:
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"state {await state_cur(client, move)} != {code}")


# -- 6 (first: before anything in this module is refused) -------------------------------------


async def test_finding_6_last_refusal_is_empty_before_any_refusal_and_one_format(client: Client) -> None:
    t, d = await ns(client)
    device = await client.nodes.objects.get_child(f"{d}:Station")
    move = await skill(client)
    device_last = await device.get_child(f"{t}:LastRefusal")
    skill_last = await move.get_child(f"{t}:LastRefusal")
    assert await device_last.read_value() == ""
    assert await skill_last.read_value() == ""
    assert await (await move.get_child(f"{t}:FailureReason")).read_value() == ""
    target = await move.get_child([f"{t}:ParameterSet", f"{d}:Target"])
    with pytest.raises(ua.uaerrors.BadOutOfRange):
        await target.write_value(ua.Variant(1100.0, ua.VariantType.Double))
    written = await skill_last.read_value()
    assert written.startswith("BadOutOfRange: Move.Target"), written
    result = await call(client, move, await move.get_child("0:Start"), ua.Variant(1100.0, ua.VariantType.Double))
    called = await skill_last.read_value()
    assert result.StatusCode.value == S.BadInvalidArgument
    assert called.startswith("BadInvalidArgument: Move.Start.Target"), called
    assert await device_last.read_value() == called


# -- 1 ----------------------------------------------------------------------------------------


async def test_finding_1_condition_variables_are_scalar(client: Client) -> None:
    t, d = await ns(client)
    cvt = client.get_node(ua.NodeId("ConditionVariableType", t))
    assert await cvt.read_value_rank() == ua.ValueRank.Scalar
    committed = ElementTree.parse(NODESET_PATH).getroot()
    declared = [e for e in committed if e.get("NodeId", "").startswith("ns=1;s=ConditionVariableType")]
    assert declared and all(e.get("ValueRank", "-1") in ("-1", "-2") for e in declared)  # absent is -1, Scalar
    assert not [e.get("NodeId") for e in committed if e.get("ValueRank") == "0"]
    device = await client.nodes.objects.get_child(f"{d}:Station")
    move = await skill(client)
    conditions = [*await (await device.get_child(f"{t}:Conditions")).get_children()]
    for folder in ("Preconditions", "Invariants", "Postconditions"):
        conditions += await (await move.get_child(f"{t}:{folder}")).get_children()
    assert conditions
    for cond in conditions:
        assert await cond.read_value_rank() == ua.ValueRank.Scalar, cond
        assert isinstance(await cond.read_value(), bool)


# -- 2 ----------------------------------------------------------------------------------------


async def test_finding_2_wrong_typed_argument_is_bad_invalid_argument_with_its_own_type_mismatch(
        client: Client) -> None:
    move = await skill(client)
    start = await move.get_child("0:Start")
    result = await call(client, move, start, ua.Variant(10.0, ua.VariantType.Double),
                        ua.Variant("slow", ua.VariantType.String))
    assert result.StatusCode.value == S.BadInvalidArgument
    assert [r.value for r in result.InputArgumentResults] == [S.Good, S.BadTypeMismatch]
    assert await state_cur(client, move) == IDLE


async def test_finding_2_out_of_range_argument_has_its_own_bad_out_of_range(client: Client) -> None:
    move = await skill(client)
    result = await call(client, move, await move.get_child("0:Start"), ua.Variant(500.0, ua.VariantType.Double))
    assert result.StatusCode.value == S.BadInvalidArgument
    assert [r.value for r in result.InputArgumentResults] == [S.BadOutOfRange]


async def test_finding_2_too_many_arguments_is_bad_too_many_arguments(client: Client) -> None:
    move = await skill(client)
    three = [ua.Variant(1.0, ua.VariantType.Double)] * 3
    assert (await call(client, move, await move.get_child("0:Start"), *three)).StatusCode.value == \
        S.BadTooManyArguments
    reset = await call(client, move, await move.get_child("0:Reset"), ua.Variant(1, ua.VariantType.Int32))
    assert reset.StatusCode.value == S.BadTooManyArguments
    assert await state_cur(client, move) == IDLE


async def test_finding_2_missing_arguments_is_bad_arguments_missing(client: Client) -> None:
    t, d = await ns(client)
    device = await client.nodes.objects.get_child(f"{d}:Station")
    methods = await device.get_child(f"{t}:Methods")
    set_error = await methods.get_child(f"{d}:SetError")
    assert (await call(client, methods, set_error)).StatusCode.value == S.BadArgumentsMissing
    wrong = await call(client, methods, set_error, ua.Variant("yes", ua.VariantType.String))
    assert wrong.StatusCode.value == S.BadInvalidArgument
    assert [r.value for r in wrong.InputArgumentResults] == [S.BadTypeMismatch]
    ok = await call(client, methods, set_error, ua.Variant(False, ua.VariantType.Boolean))
    assert ok.StatusCode.is_good() and [r.value for r in ok.InputArgumentResults] == [S.Good]


async def test_finding_2_an_integer_is_widened_to_a_double_only_when_exact(client: Client, station: DeviceServer) -> None:
    move = await skill(client)
    start = await move.get_child("0:Start")
    huge = await call(client, move, start, ua.Variant(2**53 + 1, ua.VariantType.Int64))
    assert huge.StatusCode.value == S.BadInvalidArgument
    assert [r.value for r in huge.InputArgumentResults] == [S.BadTypeMismatch]
    ok = await call(client, move, start, ua.Variant(12, ua.VariantType.Int32), ua.Variant(0, ua.VariantType.UInt16))
    assert ok.StatusCode.is_good(), ok.StatusCode
    await wait_state(client, move, COMPLETED)
    assert station.state.values["Move.Target"] == 12.0
    await move.call_method(await move.get_child("0:Reset"))
    await wait_state(client, move, IDLE)


# -- 3 ----------------------------------------------------------------------------------------


async def test_finding_3_program_state_machine_mandatory_properties_are_set(client: Client) -> None:
    move = await skill(client)
    assert await (await move.get_child("0:Deletable")).read_value() is False
    assert await (await move.get_child("0:AutoDelete")).read_value() is False
    recycle = await (await move.get_child("0:RecycleCount")).read_data_value()
    assert (recycle.Value.Value, recycle.Value.VariantType) == (0, ua.VariantType.Int32)
    t, _ = await ns(client)
    es = await move.get_child(f"{t}:ExecutionState")
    states = await (await es.get_child("0:AvailableStates")).read_value()
    assert states == [state_node_id(t, state) for state in State]
    assert [(await client.get_node(s).read_browse_name()).Name for s in states] == [s.label for s in State]
    transitions = await (await es.get_child("0:AvailableTransitions")).read_value()
    assert len(transitions) == len(harmonized_transitions())
    fresh = await skill(client, "Hang")  # never run in this module
    last = await fresh.get_child("0:LastTransition")
    for node in (last, *await last.get_children()):
        dv = await node.read_data_value()
        assert dv.Value is not None and dv.Value.Value is not None, await node.read_browse_name()


async def test_finding_3_build_info_names_this_server(client: Client) -> None:
    info = await client.get_node(ua.NodeId(ua.ObjectIds.Server_ServerStatus_BuildInfo)).read_value()
    from opcua_skills import __version__

    assert (info.ProductUri, info.ManufacturerName, info.SoftwareVersion) == (
        "urn:opcua-skills", "opcua-skills", __version__)
    assert "FreeOpcUa" not in info.ProductName


# -- 4 ----------------------------------------------------------------------------------------


class Events:
    def __init__(self) -> None:
        self.received: list[Any] = []

    def event_notification(self, event: Any) -> None:
        self.received.append(event)


async def test_finding_4_a_transition_is_one_event_on_the_skill_and_the_server(client: Client) -> None:
    t, _ = await ns(client)
    move = await skill(client)
    event_type = client.get_node(ua.NodeId("SkillTransitionEventType", t))
    on_skill, on_server = Events(), Events()
    sub_skill = await client.create_subscription(20, on_skill)
    sub_server = await client.create_subscription(20, on_server)
    await sub_skill.subscribe_events(move, event_type)
    await sub_server.subscribe_events(client.nodes.server, event_type)
    await move.call_method(await move.get_child("0:Start"), ua.Variant(21.0, ua.VariantType.Double))
    await wait_state(client, move, COMPLETED)
    for _ in range(200):
        if len(on_skill.received) >= 4 and len(on_server.received) >= 4:
            break
        await asyncio.sleep(0.02)
    await sub_skill.delete()
    await sub_server.delete()
    await move.call_method(await move.get_child("0:Reset"))
    assert len(on_skill.received) == len(on_server.received) == 4  # Idle..Completed
    assert [(e.EventId, e.Time) for e in on_skill.received] == [(e.EventId, e.Time) for e in on_server.received]
    assert len({e.EventId for e in on_server.received}) == 4


# -- 5 ----------------------------------------------------------------------------------------


async def test_finding_5_publish_is_answered_once_the_last_subscription_is_deleted(
        station: DeviceServer, caplog: pytest.LogCaptureFixture) -> None:
    caplog.set_level(logging.INFO, logger="asyncua.client.ua_session")
    async with Client(station.endpoint) as c:
        sub = await c.create_subscription(50, Events())
        await sub.subscribe_data_change(c.nodes.server_state)
        await asyncio.sleep(0.2)
        publishing = c.uaclient._publish_task
        assert publishing is not None and not publishing.done()
        await sub.delete()
        await asyncio.wait_for(asyncio.shield(publishing), 3)  # the queued Publish got its answer
    assert "BadNoSubscription received" in caplog.text
    assert "unknown subscription" not in caplog.text


# -- 7 ----------------------------------------------------------------------------------------


class Changes:
    def __init__(self) -> None:
        self.values: dict[ua.NodeId, Any] = {}
        self.statuses: list[ua.StatusCode] = []
        self.changed = asyncio.Event()

    def datachange_notification(self, node: Node, val: Any, data: Any) -> None:
        self.values[node.nodeid] = val
        self.changed.set()

    def status_change_notification(self, status: ua.StatusChangeNotification) -> None:
        self.statuses.append(status.Status)

    async def until(self, wanted: dict[ua.NodeId, Any]) -> None:
        async with asyncio.timeout(5):
            while any(self.values.get(n) != v for n, v in wanted.items()):
                self.changed.clear()
                await self.changed.wait()


async def test_finding_7_an_immediate_subscription_outlives_a_burst_of_more_changes_than_its_lifetime(
        station: DeviceServer, client: Client) -> None:
    nodes = [n for s in station.skills.values() for n in (s.nodes.result, s.nodes.failure_reason,
                                                           s.nodes.last_refusal)]
    before = {n: await client.get_node(n).read_value() for n in nodes}
    assert len(nodes) > 3
    seen = Changes()
    sub = await client.create_subscription(subscription_parameters(0, keepalive_count=1, lifetime_count=3), seen)
    try:
        await sub.subscribe_data_change([client.get_node(n) for n in nodes])
        await seen.until(before)
        burst = {n: f"burst {i}" for i, n in enumerate(nodes)}
        for n, text in burst.items():  # server side, in one go: no Publish request arrives in between
            await station.server.write_attribute_value(n, ua.DataValue(ua.Variant(text, ua.VariantType.String)))
        await seen.until(burst)  # asyncua expired the subscription after 3 of them
        assert seen.statuses == []
    finally:
        for n, value in before.items():  # what the device last published, as it remembers it
            await station.server.write_attribute_value(n, ua.DataValue(ua.Variant(value, ua.VariantType.String)))
        await sub.delete()
