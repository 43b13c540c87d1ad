"""The skill contract of DESIGN section 4 from a real asyncua client, by browse names only.

Every rejection is checked with its status code and the state read back unchanged. The suite
runs twice: against the Station's device skills, and against composite skills that a module
orchestrator publishes over them (DESIGN section 7: the same contract at every level).
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Mapping
from dataclasses import dataclass
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, Node, ua

from opcua_skills.bt import Node as TreeNode
from opcua_skills.client import Module
from opcua_skills.client.composite import CompositeSkill
from opcua_skills.codec import BAD_CONDITION_NOT_SATISFIED
from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio(loop_scope="module")

IDLE, STARTING, EXECUTE, COMPLETED, STOPPED, ABORTED, HELD = 16, 8, 64, 131072, 4, 512, 2048


class Skill:
    """A skill found by browse names, with the nodes a test reads."""

    def __init__(self, client: Client, node: Node, tidx: int, didx: int) -> None:
        self.client, self.node, self.t, self.d = client, node, tidx, didx

    async def child(self, *path: str) -> Node:
        return await self.node.get_child(list(path))

    async def value(self, *path: str) -> Any:
        return await (await self.child(*path)).read_value()

    async def state_cur(self) -> int:
        return int(await self.value(f"{self.t}:StateCur"))

    async def snapshot(self) -> dict[str, Any]:
        t = self.t
        return {
            "StateCur": await self.value(f"{t}:StateCur"),
            "CommandEn": await self.value(f"{t}:CommandEn"),
            "Exec": (await self.value(f"{t}:ExecutionState", "0:CurrentState")).Text,
            "Part10": (await self.value("0:CurrentState")).Text,
            "Result": await self.value(f"{t}:Result"),
            "Params": [await c.read_value() for c in await (await self.child(f"{t}:ParameterSet")).get_children()],
        }

    async def call(self, method: str, *args: Any) -> Any:
        ns = 0 if method != "Abort" else self.t
        return await self.node.call_method(await self.child(f"{ns}:{method}"), *args)

    async def wait_state(self, code: int, timeout: float = 5.0) -> None:
        deadline = asyncio.get_running_loop().time() + timeout
        while await self.state_cur() != code:
            if asyncio.get_running_loop().time() > deadline:
                raise AssertionError(f"state {await self.state_cur()} != {code}")
            await asyncio.sleep(0.01)

    async def to_idle(self) -> None:
        cur = await self.state_cur()
        if cur in (EXECUTE, STARTING, HELD):
            await self.call("Halt")
            await self.wait_state(STOPPED)
            cur = STOPPED
        if cur in (COMPLETED, STOPPED, ABORTED):
            await self.call("Reset")
        await self.wait_state(IDLE)


@dataclass
class Target:
    """Where the skills under test live, and the Station behind them."""

    server: DeviceServer  # the server that runs the skills (its state holds their parameters)
    client: Client  # connected to ``server``
    device: str  # the object under Objects that carries the skills
    station_client: Client  # connected to the Station (for its SetError method)


def move_tree(module: Module, params: Mapping[str, Any]) -> TreeNode:
    return module.skill("Station.Move", Target="{Target}", Duration="{Duration}", Reached="{Reached}")


COMPOSITES = [
    CompositeSkill(
        "Move", move_tree,
        parameters={"Target": {"type": "Double", "unit": "mm", "min": 0.0, "max": 100.0, "default": -1.0,
                               "unset": -1.0},
                    "Duration": {"type": "Double", "unit": "s", "min": 0.0, "max": 60.0, "default": 0.0}},
        results={"Reached": {"type": "Double", "unit": "mm"}},
        pre={"TargetSet": "Target >= 0"}, inv=["Station.NoError"],
        post={"AtTarget": "abs(Station.Position - Target) <= 0.001"}),
    CompositeSkill("Fail", lambda module, params: module.skill("Station.Fail"), inv=["Station.NoError"]),
]


@pytest_asyncio.fixture(loop_scope="module", scope="module", params=["device", "composite"])
async def target(request: pytest.FixtureRequest, station: DeviceServer, client: Client) -> AsyncIterator[Target]:
    if request.param == "device":
        yield Target(station, client, "Station", client)
        return
    async with Module.connect([station.endpoint], name="Module1") as module:
        published = await module.publish(COMPOSITES)
        async with Client(published.endpoint) as module_client:
            yield Target(published, module_client, "Module1", client)


async def find_skill(client: Client, name: str, device: str = "Station") -> Skill:
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    didx = await client.get_namespace_index(f"urn:opcua-skills:{device}")
    node = await client.nodes.objects.get_child([f"{didx}:{device}", f"{tidx}:Skills", f"{didx}:{name}"])
    return Skill(client, node, tidx, didx)


@pytest.fixture
async def move(target: Target) -> Skill:
    skill = await find_skill(target.client, "Move", target.device)
    await skill.to_idle()
    return skill


async def expect_refusal(skill: Skill, code: int, method: str, *args: Any) -> None:
    before = await skill.snapshot()
    with pytest.raises(ua.UaStatusCodeError) as info:
        await skill.call(method, *args)
    assert info.value.code == code, info.value
    assert await skill.snapshot() == before


async def test_browse_finds_the_address_space_by_names(client: Client, station: DeviceServer) -> None:
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    didx = await client.get_namespace_index("urn:opcua-skills:Station")
    dev = await client.nodes.objects.get_child(f"{didx}:Station")
    assert dev.nodeid == ua.NodeId("Station", didx)
    names = {(await c.read_browse_name()).to_string() for c in await dev.get_children()}
    assert {f"{tidx}:{n}" for n in ("Identification", "State", "Conditions", "Capabilities", "Skills", "Methods")} <= names
    manufacturer = await dev.get_child([f"{tidx}:Identification", f"{tidx}:Manufacturer"])
    assert await manufacturer.read_value() == "opcua-skills"
    pos = await dev.get_child([f"{tidx}:State", f"{didx}:Position"])
    eu = await (await pos.get_child("0:EngineeringUnits")).read_value()
    assert eu.DisplayName.Text == "mm"
    cond = await dev.get_child([f"{tidx}:Conditions", f"{didx}:AtTarget"])
    assert await (await cond.get_child(f"{tidx}:Expression")).read_value() == "abs(Position - Target) <= 0.001"
    assert await (await cond.get_child(f"{tidx}:Predicate")).read_value() == "station.at_target"
    cap = await dev.get_child([f"{tidx}:Capabilities", f"{didx}:Positioning"])
    realized = await cap.get_referenced_nodes(ua.NodeId("IsRealizedBy", tidx))
    assert [n.nodeid.Identifier for n in realized] == ["Station.Skills.Move"]
    move = await find_skill(client, "Move")
    assert (await move.node.read_type_definition()) == ua.NodeId("SkillType", tidx)
    target = await move.child(f"{tidx}:ParameterSet", f"{didx}:Target")
    assert target.nodeid == ua.NodeId("Station.Skills.Move.ParameterSet.Target", didx)
    rng = await (await target.get_child("0:EURange")).read_value()
    assert (rng.Low, rng.High) == (0.0, 100.0)
    args = await (await move.child("0:Start", "0:InputArguments")).read_value()
    assert [a.Name for a in args] == ["Target", "Duration"]
    for folder, cond_name in (("Preconditions", "TargetSet"), ("Invariants", "NoError"), ("Postconditions", "AtTarget")):
        assert isinstance(await move.value(f"{tidx}:{folder}", f"{didx}:{cond_name}"), bool)
    assert await move.state_cur() == IDLE
    assert (await move.value("0:CurrentState")).Text == "Ready"


async def test_packml_style_start_with_arguments_runs_to_completed(move: Skill) -> None:
    await move.call("Start", 12.5, 0.05)
    await move.wait_state(COMPLETED)
    assert await move.value(f"{move.t}:Result") == "Success"
    assert await move.value("0:FinalResultData", f"{move.d}:Reached") == 12.5
    assert (await move.value("0:CurrentState")).Text == "Halted"
    await move.call("Reset")
    await move.wait_state(IDLE)
    assert (await move.value("0:CurrentState")).Text == "Ready"
    assert (await move.value("0:LastTransition")).Text == "HaltedToReady"


async def test_part10_style_write_parameters_then_start_without_arguments(move: Skill) -> None:
    target = await move.child(f"{move.t}:ParameterSet", f"{move.d}:Target")
    await target.write_value(ua.Variant(33.0, ua.VariantType.Double))
    await move.call("Start")
    await move.wait_state(COMPLETED)
    assert await move.value("0:FinalResultData", f"{move.d}:Reached") == 33.0
    await move.call("Reset")


async def test_mtp_style_commandop_and_statecur(move: Skill) -> None:
    target = await move.child(f"{move.t}:ParameterSet", f"{move.d}:Target")
    await target.write_value(ua.Variant(44.0, ua.VariantType.Double))
    op = await move.child(f"{move.t}:CommandOp")
    assert await move.value(f"{move.t}:CommandEn") == 4 + 256  # Start, Abort
    await op.write_value(ua.Variant(4, ua.VariantType.UInt32))
    await move.wait_state(COMPLETED)
    await op.write_value(ua.Variant(2, ua.VariantType.UInt32))
    await move.wait_state(IDLE)
    with pytest.raises(ua.UaStatusCodeError) as info:
        await op.write_value(ua.Variant(2, ua.VariantType.UInt32))  # Reset in Idle
    assert info.value.code == ua.StatusCodes.BadInvalidState
    with pytest.raises(ua.UaStatusCodeError) as info:
        await op.write_value(ua.Variant(3, ua.VariantType.UInt32))  # no such command
    assert info.value.code == ua.StatusCodes.BadOutOfRange
    assert await move.state_cur() == IDLE


async def test_postcondition_already_true_goes_straight_to_completed(move: Skill) -> None:
    await move.call("Start", 7.0)
    await move.wait_state(COMPLETED)
    await move.call("Reset")
    await move.wait_state(IDLE)
    await move.call("Start", 7.0, 30.0)  # already at 7.0: no 30 s wait
    await move.wait_state(COMPLETED, timeout=2.0)
    await move.call("Reset")


@pytest.mark.parametrize(
    ("args", "code"),
    [
        ((1.0, 0.0, 3.0), ua.StatusCodes.BadTooManyArguments),
        (("far",), ua.StatusCodes.BadInvalidArgument),  # the argument's own result: BadTypeMismatch
        ((True,), ua.StatusCodes.BadInvalidArgument),
        ((500.0,), ua.StatusCodes.BadInvalidArgument),  # its own result: BadOutOfRange
        ((float("nan"),), ua.StatusCodes.BadInvalidArgument),
        ((float("inf"),), ua.StatusCodes.BadInvalidArgument),
        (([1.0, 2.0],), ua.StatusCodes.BadInvalidArgument),
    ],
    ids=["too-many", "string", "bool", "range", "nan", "inf", "array"],
)
async def test_start_rejections_change_nothing(move: Skill, args: tuple[Any, ...], code: int) -> None:
    await expect_refusal(move, code, "Start", *args)


async def test_precondition_refusal_names_the_condition(target: Target) -> None:
    fresh = await find_skill(target.client, "Move", target.device)
    await fresh.to_idle()
    target.server.state.set("Move.Target", -1.0)
    await asyncio.sleep(0.05)
    await expect_refusal(fresh, BAD_CONDITION_NOT_SATISFIED, "Start")
    assert "TargetSet" in await fresh.value(f"{fresh.t}:LastRefusal")


@pytest.mark.parametrize("method", ["Reset", "Halt", "Suspend", "Resume"])
async def test_commands_not_allowed_in_idle_are_bad_invalid_state(move: Skill, method: str) -> None:
    await expect_refusal(move, ua.StatusCodes.BadInvalidState, method)


async def test_arguments_to_argumentless_methods_are_refused(move: Skill) -> None:
    await expect_refusal(move, ua.StatusCodes.BadTooManyArguments, "Reset", 1)


async def test_halt_stops_a_running_skill_and_parameters_are_locked(move: Skill) -> None:
    await move.call("Start", 60.0, 30.0)
    await move.wait_state(EXECUTE)
    target = await move.child(f"{move.t}:ParameterSet", f"{move.d}:Target")
    with pytest.raises(ua.UaStatusCodeError) as info:
        await target.write_value(ua.Variant(10.0, ua.VariantType.Double))
    assert info.value.code == ua.StatusCodes.BadInvalidState
    assert await target.read_value() == 60.0
    await expect_refusal(move, ua.StatusCodes.BadInvalidState, "Start")
    await move.call("Halt")
    await move.wait_state(STOPPED)
    assert await move.value(f"{move.t}:Result") == "Halted"
    await move.call("Reset")
    await move.wait_state(IDLE)


async def test_parameter_writes_are_checked(move: Skill) -> None:
    target = await move.child(f"{move.t}:ParameterSet", f"{move.d}:Target")
    before = await target.read_value()
    for value, code in ((ua.Variant(101.0, ua.VariantType.Double), ua.StatusCodes.BadOutOfRange),
                        (ua.Variant("x", ua.VariantType.String), ua.StatusCodes.BadTypeMismatch),
                        (ua.Variant(float("nan"), ua.VariantType.Double), ua.StatusCodes.BadOutOfRange)):
        with pytest.raises(ua.UaStatusCodeError) as info:
            await target.write_value(value)
        assert info.value.code == code
        assert await target.read_value() == before


async def test_suspend_resume_and_abort(move: Skill) -> None:
    await move.call("Start", 61.0, 30.0)
    await move.wait_state(EXECUTE)
    await move.call("Suspend")
    await move.wait_state(HELD)
    assert (await move.value("0:CurrentState")).Text == "Suspended"
    await move.call("Resume")
    await move.wait_state(EXECUTE)
    await move.call("Abort")
    await move.wait_state(ABORTED)
    assert await move.value(f"{move.t}:Result") == "Aborted"
    await move.call("Reset")
    await move.wait_state(IDLE)


async def test_skill_failure_goes_to_stopped_with_reason(target: Target) -> None:
    fail = await find_skill(target.client, "Fail", target.device)
    await fail.to_idle()
    await fail.call("Start")
    await fail.wait_state(STOPPED)
    assert await fail.value(f"{fail.t}:Result") == "Failure"
    assert await fail.value(f"{fail.t}:FailureReason") in (
        "Fail always fails",  # the device's own reason
        "Station.Fail stopped: Fail always fails")  # the composite names the failing leaf
    await fail.call("Reset")


async def test_invariant_violation_halts_the_skill(target: Target, move: Skill) -> None:
    await move.call("Start", 70.0, 30.0)
    await move.wait_state(EXECUTE)
    station = await find_skill(target.station_client, "Move")  # for the Station's namespace indexes
    set_error = await target.station_client.nodes.objects.get_child(
        [f"{station.d}:Station", f"{station.t}:Methods", f"{station.d}:SetError"])
    await (await set_error.get_parent()).call_method(set_error, True)
    await move.wait_state(STOPPED)
    assert await move.value(f"{move.t}:Result") == "Failure"
    assert "NoError" in await move.value(f"{move.t}:FailureReason")
    await (await set_error.get_parent()).call_method(set_error, False)
    await move.call("Reset")
    await move.wait_state(IDLE)
    assert await move.value(f"{move.t}:FailureReason") == ""


async def transition_events(client: Client, notifier: Any, move: Skill) -> tuple[Any, list[Any]]:
    """A subscription to ``move``'s SkillTransitionEventType events on ``notifier``, and the list they land in."""
    received: list[Any] = []

    class Handler:
        def event_notification(self, event: Any) -> None:
            received.append(event)

    sub = await client.create_subscription(
        ua.CreateSubscriptionParameters(RequestedPublishingInterval=0, RequestedLifetimeCount=1000,
                                        RequestedMaxKeepAliveCount=10, MaxNotificationsPerPublish=0,
                                        PublishingEnabled=True, Priority=0), Handler())
    await sub.subscribe_events(notifier, client.get_node(ua.NodeId("SkillTransitionEventType", move.t)))
    return sub, received


async def collect(sub: Any, received: list[Any], n: int) -> None:
    """Wait up to 2 s for ``n`` events in ``received``, then delete the subscription."""
    for _ in range(100):
        if len(received) >= n:
            break
        await asyncio.sleep(0.02)
    await sub.delete()


async def test_transition_events_arrive_with_from_and_to_state(target: Target, move: Skill) -> None:
    sub, received = await transition_events(target.client, move.node, move)
    await move.call("Start", 80.0, 0.0)
    await move.wait_state(COMPLETED)
    await move.call("Reset")
    await move.wait_state(IDLE)
    await collect(sub, received, 6)
    pairs = [(e.FromState.Text, e.ToState.Text) for e in received]
    assert pairs == [("Idle", "Starting"), ("Starting", "Execute"), ("Execute", "Completing"),
                     ("Completing", "Completed"), ("Completed", "Resetting"), ("Resetting", "Idle")]
    assert received[0].Transition.Text == "IdleToStarting"


async def test_transition_events_reach_a_server_object_subscriber_after_cycles_nobody_watched(
        target: Target, move: Skill) -> None:
    """Events are not built while no subscription monitors events; one that starts later (on the
    Server object, a notifier above the skill) gets the very next transition's."""
    await move.call("Start", 20.0, 0.0)  # nobody monitors events now
    await move.wait_state(COMPLETED)
    sub, received = await transition_events(target.client, target.client.nodes.server, move)
    await move.call("Reset")
    await move.wait_state(IDLE)
    await collect(sub, received, 2)
    assert [(e.FromState.Text, e.ToState.Text) for e in received] == [("Completed", "Resetting"),
                                                                      ("Resetting", "Idle")]


async def test_device_method_refusal_is_readable_in_the_devices_last_refusal(target: Target) -> None:
    """A device method's refusal has its reason on the wire, as a skill's has in its LastRefusal."""
    station = await find_skill(target.station_client, "Move")  # for the Station's namespace indexes
    device = await target.station_client.nodes.objects.get_child([f"{station.d}:Station"])
    set_error = await device.get_child([f"{station.t}:Methods", f"{station.d}:SetError"])
    last = await device.get_child(f"{station.t}:LastRefusal")
    with pytest.raises(ua.uaerrors.BadInvalidArgument):
        await (await set_error.get_parent()).call_method(set_error, ua.Variant("yes", ua.VariantType.String))
    assert "SetError.Error" in await last.read_value()
    with pytest.raises(ua.uaerrors.BadArgumentsMissing):
        await (await set_error.get_parent()).call_method(set_error)
    assert await last.read_value() == "BadArgumentsMissing: SetError takes 1 argument, got 0"
    assert await (await device.get_child([f"{station.t}:State", f"{station.d}:Error"])).read_value() is False
