"""The orchestrator halts only runs that need it: none of its Halts is refused by a server.

A reactive parent halts a leaf when the leaf's skill is ending anyway: an invariant went false
(the server's own Skill_BT stops the skill) or the postcondition came true (it completes). The
Station's Move here is slow to end (``halt_delay``), so the tree sees the reason while the server
still ends the run; a Halt then would be refused ("Stop is not allowed in state Stopped") or,
worse, turn a completing run into a stopped one.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
import pytest_asyncio
from skill_rig import back_to_idle

from opcua_skills.bt import ReactiveFallback, ReactiveSequence, Status
from opcua_skills.client import Module
from opcua_skills.client.monitor import Change
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def slow_station(devices_dir: Path) -> AsyncIterator[DeviceServer]:
    path = devices_dir / "station.yaml"
    move = 'Move:  {set: {Position: "$Target"}, results: {Reached: "$Target"}}'
    text = path.read_text(encoding="utf-8")
    assert move in text
    slow = 'Move:  {set: {Position: "$Target"}, results: {Reached: "$Target"}, ignore_halt: true, halt_delay: 0.3}'
    spec = load_device(path, text=text.replace(move, slow))
    async with DeviceServer(spec, journal=None) as server:
        yield server


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def module(slow_station: DeviceServer) -> AsyncIterator[Module]:
    async with Module.connect([slow_station.endpoint]) as m:
        yield m


class Refusals:
    """Every LastRefusal the server publishes while the block runs (seen over OPC UA)."""

    def __init__(self, module: Module) -> None:
        self.module = module
        self.seen: list[str] = []

    def _changed(self, change: Change) -> None:
        if change.kind == "refusal" and isinstance(change.value, str) and change.value.strip():
            self.seen.append(f"{change.key}: {change.value}")

    def __enter__(self) -> Refusals:
        self._off = self.module.monitor.listen(self._changed)
        return self

    def __exit__(self, *exc: object) -> None:
        self._off()


async def fresh(server: DeviceServer) -> None:
    """Move back to Idle, no error, the slide at 0."""
    server.state.set("Error", False)
    server.state.set("Position", 0.0)
    await back_to_idle(server.skills["Move"])
    await asyncio.sleep(0.05)  # the client's cache follows


async def when_executing(server: DeviceServer, change: str, value: object) -> None:
    while server.skills["Move"].state is not State.EXECUTE:
        await asyncio.sleep(0.01)
    await asyncio.sleep(0.05)
    server.state.set(change, value)


async def test_a_skill_its_server_stops_for_a_false_invariant_gets_no_halt(
        module: Module, slow_station: DeviceServer) -> None:
    await fresh(slow_station)
    move = slow_station.skills["Move"]
    causes: list[str] = []
    listener = lambda skill, t: causes.append(f"{t.name} by {t.cause}") if skill is move else None  # noqa: E731
    slow_station.transition_listeners.append(listener)
    tree = ReactiveSequence("Guarded", [module.condition("Station.NoError"),
                                        module.skill("Station.Move", Target=30.0, Duration=30.0)])
    with Refusals(module) as refusals:
        fault = asyncio.create_task(when_executing(slow_station, "Error", True))
        result = await module.run(tree, timeout=10)
        await fault
        await asyncio.sleep(0.1)  # a late refusal is published by now
    assert result.status is Status.FAILURE and "Station.NoError is false" in result.failure_reason
    slow_station.transition_listeners.remove(listener)
    assert refusals.seen == []
    assert "ExecuteToStopping by Fail" in causes and not any(c.endswith("by Stop") for c in causes), causes
    assert move.state in (State.IDLE, State.RESETTING)  # stopped by itself, then reset by the leaf


async def test_a_skill_whose_postcondition_comes_true_completes_without_a_halt(
        module: Module, slow_station: DeviceServer) -> None:
    await fresh(slow_station)
    move = slow_station.skills["Move"]
    transitions: list[State] = []
    listener = lambda skill, t: transitions.append(t.target) if skill is move else None  # noqa: E731
    slow_station.transition_listeners.append(listener)
    tree = ReactiveFallback("Reach", [module.condition("Station.AtTarget"),
                                      module.skill("Station.Move", Target=40.0, Duration=30.0)])
    with Refusals(module) as refusals:
        arrive = asyncio.create_task(when_executing(slow_station, "Position", 40.0))
        result = await module.run(tree, timeout=10)
        await arrive
        await asyncio.sleep(0.1)
    slow_station.transition_listeners.remove(listener)
    assert result.ok, result.failure_reason
    assert refusals.seen == []
    assert State.COMPLETED in transitions and State.STOPPING not in transitions, transitions
