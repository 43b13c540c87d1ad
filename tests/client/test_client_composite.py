"""Composite skills: a module's tree published as a skill with the device-skill contract, and a
cell that runs it as a RemoteSkill (halting at the cell reaches the device, two servers down)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator, Mapping
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, ua
from skill_rig import back_to_idle

from opcua_skills.bt import Node, ReactiveSequence, Sequence, Status
from opcua_skills.client import Module
from opcua_skills.client.composite import CompositeSkill
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import Command, State

pytestmark = pytest.mark.asyncio(loop_scope="module")


def deliver(module: Module, params: Mapping[str, Any]) -> Node:
    return Sequence("Deliver", [
        module.skill("Station.Move", Target="{Target}", Duration="{Duration}", Reached="{Reached}"),
        module.skill("Station.Count"),
    ])


TASK = CompositeSkill(
    "Deliver", deliver,
    parameters={"Target": {"type": "Double", "unit": "mm", "min": 0.0, "max": 100.0, "default": -1.0, "unset": -1.0},
                "Duration": {"type": "Double", "unit": "s", "min": 0.0, "max": 60.0, "default": 0.05}},
    results={"Reached": {"type": "Double", "unit": "mm"}},
    pre={"TargetSet": "Target >= 0"}, inv=["Station.NoError"], post=["Station.AtTarget"],
    description="Move the station to Target and count")


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def cell(station: DeviceServer) -> AsyncIterator[tuple[Module, DeviceServer, Module]]:
    async with Module.connect([station.endpoint], name="Module1") as module:
        published = await module.publish([TASK])
        async with Module.connect([published.endpoint], name="Cell") as cell_module:
            yield module, published, cell_module


async def test_published_skill_is_browsed_like_a_device_skill(cell: tuple[Module, DeviceServer, Module]) -> None:
    _module, _server, cell_module = cell
    task = cell_module.skills["Module1.Deliver"]
    assert task.state is State.IDLE
    assert set(task.parameters) == {"Target", "Duration"}
    assert task.parameters["Target"].range == (0.0, 100.0)
    assert task.results["Reached"].unit == "mm"
    assert task.post == [("Station_AtTarget", "station.at_target")]
    assert task.inv == [("Station_NoError", "station.no_error")]
    assert [c for c, _p in task.pre] == ["TargetSet"]


async def test_cell_runs_the_composite_skill(cell: tuple[Module, DeviceServer, Module], station: DeviceServer) -> None:
    _module, _server, cell_module = cell
    station.state.set("Position", 0.0)
    result = await cell_module.run(cell_module.skill("Module1.Deliver", Target=42.0, Reached="{reached}"),
                                   timeout=20)
    assert result.ok, result
    assert station.state["Position"] == 42.0


async def test_refused_precondition_and_out_of_range(cell: tuple[Module, DeviceServer, Module],
                                                     station: DeviceServer) -> None:
    _module, server, cell_module = cell
    await _reset(server)
    station.state.set("Position", 0.0)  # the postcondition is false again
    server.state.set("Deliver.Target", -1.0)  # and the target unset
    await asyncio.sleep(0.1)
    result = await cell_module.run(cell_module.skill("Module1.Deliver"), timeout=10)
    assert "BadRequestNotAllowed" in result.failure_reason and "TargetSet" in result.failure_reason
    result = await cell_module.run(cell_module.skill("Module1.Deliver", Target=1000.0), timeout=10)
    assert "BadOutOfRange" in result.failure_reason
    assert server.skills["Deliver"].state is State.IDLE


async def test_halting_at_the_cell_reaches_the_device(cell: tuple[Module, DeviceServer, Module],
                                                      station: DeviceServer) -> None:
    _module, server, cell_module = cell
    await _reset(server)
    station.state.set("Position", 0.0)
    station.state.set("Counter", 0)
    tree = ReactiveSequence("CellTask", [cell_module.condition("Module1.Station_NoError"),
                                         cell_module.skill("Module1.Deliver", Target=55.0, Duration=30.0)])
    halted: list[State] = []

    def seen(skill: Any, transition: Any) -> None:
        if skill.name == "Move":
            halted.append(transition.target)

    station.transition_listeners.append(seen)

    async def fault() -> None:
        while station.skills["Move"].state is not State.EXECUTE:
            await asyncio.sleep(0.01)
        # an invariant of the cell's tree turns false: the cell halts Module1.Deliver, which halts Station.Move
        station.state.set("Error", True)

    task = asyncio.create_task(fault())
    try:
        result = await cell_module.run(tree, timeout=20)
    finally:
        await task
        station.transition_listeners.remove(seen)
    assert result.status is Status.FAILURE
    assert State.STOPPING in halted and State.STOPPED in halted
    assert server.skills["Deliver"].result in ("Halted", "Failure", "None")
    assert station.state["Position"] == 0.0  # never arrived
    station.state.set("Error", False)


async def test_contract_methods_commandop_and_events(cell: tuple[Module, DeviceServer, Module],
                                                     station: DeviceServer) -> None:
    """The composite skill answers Part 10 and MTP clients like a device skill."""
    _module, server, _cell = cell
    await _reset(server)
    station.state.set("Position", 0.0)
    rt = server.skills["Deliver"]
    events: list[Any] = []

    class Handler:
        def event_notification(self, event: Any) -> None:
            events.append(event)

    async with Client(server.endpoint) as c:
        root = c.get_node(rt.nodes.root)
        sub = await c.create_subscription(0, Handler())
        await sub.subscribe_events(root, c.get_node(ua.NodeId("SkillTransitionEventType", server.types_idx)))
        # Part 10 style: write ParameterSet, Start without arguments
        await c.get_node(rt.nodes.parameters["Target"]).write_value(ua.Variant(5.0, ua.VariantType.Double))
        await c.get_node(rt.nodes.parameters["Duration"]).write_value(ua.Variant(0.01, ua.VariantType.Double))
        await root.call_method(c.get_node(rt.nodes.methods["Start"]))
        await _wait_state(rt, State.COMPLETED)
        assert rt.result == "Success"  # C_post (Station.AtTarget) turned true: Skill_BT succeeds
        with pytest.raises(ua.UaStatusCodeError):  # Start is not allowed in Completed
            await root.call_method(c.get_node(rt.nodes.methods["Start"]))
        # MTP style: CommandOp
        await c.get_node(rt.nodes.command_op).write_value(ua.Variant(int(Command.RESET), ua.VariantType.UInt32))
        assert rt.state is State.IDLE
        assert int(await c.get_node(rt.nodes.state_cur).read_value()) == int(State.IDLE)
        # postcondition already true: straight to Completed
        await root.call_method(c.get_node(rt.nodes.methods["Start"]), ua.Variant(5.0, ua.VariantType.Double))
        await _wait_state(rt, State.COMPLETED)
        await asyncio.sleep(0.2)
        await sub.delete()
    assert len(events) >= 5


async def _wait_state(rt: Any, state: State, timeout: float = 10) -> None:
    async with asyncio.timeout(timeout):
        while rt.state is not state:
            await asyncio.sleep(0.01)


async def _reset(server: DeviceServer) -> None:
    await back_to_idle(server.skills["Deliver"], timeout=15)
