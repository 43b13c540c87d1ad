"""Module, RemoteSkill and RemoteCondition against a real Station server on 127.0.0.1."""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from skill_rig import back_to_idle

from opcua_skills.bt import Blackboard, Fallback, ReactiveSequence, Sequence, Status
from opcua_skills.client import Module, RemoteSkill
from opcua_skills.client.connection import Connection
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State

STATION_FILE = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices" / "station.yaml"

pytestmark = pytest.mark.asyncio(loop_scope="module")


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def module(station: DeviceServer) -> AsyncIterator[Module]:
    async with Module.connect([station.endpoint]) as m:
        yield m


async def idle(station: DeviceServer, skill: str) -> None:
    """Bring a skill back to Idle and clear the error (tests share one server)."""
    station.state.set("Error", False)
    await back_to_idle(station.skills[skill])


async def test_browse_by_names(module: Module) -> None:
    dev = module.devices["Station"]
    assert set(module.skills) == {"Station.Move", "Station.Count", "Station.Fail", "Station.Hang"}
    move = module.skills["Station.Move"]
    assert move.pre == [("TargetSet", "station.target_set")]
    assert move.inv == [("NoError", "station.no_error")]
    assert move.post == [("AtTarget", "station.at_target")]
    assert (move.priority, move.cost) == (0, 1.0)
    target = move.parameters["Target"]
    assert (target.type, target.unit, target.range) == ("Double", "mm", (0.0, 100.0))
    assert move.results["Reached"].type == "Double"
    assert dev.capabilities["Positioning"].realized_by == ["Move"]
    assert dev.state["Position"].unit == "mm"
    assert dev.conditions["AtTarget"].expression == "abs(Position - Target) <= 0.001"
    assert dev.conditions["NoError"].value is True
    assert "SetError" in dev.methods and dev.methods["SetError"].inputs == ["Error"]
    assert move.state is State.IDLE


async def test_sequence_runs_and_results_reach_the_blackboard(module: Module, station: DeviceServer) -> None:
    await idle(station, "Move")
    bb = Blackboard({"target": 7.0})
    tree = Sequence("T", [module.skill("Station.Move", Target="{target}", Duration=0.05, Reached="{reached}"),
                          module.skill("Station.Count", Count="{count}")])
    result = await module.run(tree, blackboard=bb, timeout=10)
    assert result.status is Status.SUCCESS, result
    assert bb["reached"] == 7.0
    assert isinstance(bb["count"], int)
    assert [e.status for e in result.trace if e.path == "T/Station.Move"] == ["RUNNING", "SUCCESS"]
    # a second run resets the Completed skill first and starts it again
    result = await module.run(module.skill("Station.Count"), timeout=10)
    assert result.ok


async def test_refused_start_is_failure_with_the_reason(module: Module, station: DeviceServer) -> None:
    await idle(station, "Move")
    station.state.set("Move.Target", -1.0)
    leaf = module.skill("Station.Move")  # Target unset: precondition TargetSet is false
    result = await module.run(leaf, timeout=10)
    assert result.status is Status.FAILURE
    assert "BadRequestNotAllowed" in result.failure_reason
    assert "precondition TargetSet is false" in result.failure_reason
    assert leaf.status_code == "BadRequestNotAllowed"
    result = await module.run(module.skill("Station.Move", Target=500.0), timeout=10)
    assert "BadOutOfRange" in result.failure_reason
    assert station.skills["Move"].state is State.IDLE


async def test_failure_reason_and_fallback_alternative(module: Module, station: DeviceServer) -> None:
    await idle(station, "Fail")
    await idle(station, "Count")
    tree = Fallback("F", [module.skill("Station.Fail"), module.skill("Station.Count")])
    result = await module.run(tree, timeout=10)
    assert result.ok
    fail = [e for e in result.trace if e.path == "F/Station.Fail" and e.status == "FAILURE"]
    assert fail and "Fail always fails" in fail[0].reason


async def test_condition_on_a_variable_halts_the_running_skill(module: Module, station: DeviceServer) -> None:
    await idle(station, "Move")
    station.state.set("Position", 0.0)
    tree = ReactiveSequence("R", [module.condition("Station.Position < 50"),
                                  module.skill("Station.Move", Target=20.0, Duration=30.0)])
    stopping: list[float] = []

    def seen(skill: object, transition: object) -> None:
        if getattr(skill, "name", "") == "Move" and getattr(transition, "target", None) is State.STOPPING:
            stopping.append(time.perf_counter())

    station.transition_listeners.append(seen)
    flipped: list[float] = []

    async def flip() -> None:
        while station.skills["Move"].state is not State.EXECUTE:
            await asyncio.sleep(0.01)
        flipped.append(time.perf_counter())
        station.state.set("Position", 60.0)

    task = asyncio.create_task(flip())
    try:
        result = await module.run(tree, timeout=10)
    finally:
        station.transition_listeners.remove(seen)
        await task
    assert result.status is Status.FAILURE
    assert "Station.Position < 50 is false" in result.failure_reason
    assert stopping and stopping[0] - flipped[0] < 1.0
    # the halt waited for Stopped and reset the skill
    assert station.skills["Move"].state in (State.IDLE, State.RESETTING)
    station.state.set("Position", 0.0)


async def test_condition_variable_leaf(module: Module, station: DeviceServer) -> None:
    station.state.set("Error", True)
    await asyncio.sleep(0.1)
    result = await module.run(module.condition("Station.NoError"), timeout=5)
    assert result.status is Status.FAILURE and "Station.NoError is false" in result.failure_reason
    station.state.set("Error", False)
    await asyncio.sleep(0.1)
    assert (await module.run(module.condition("Station.NoError"), timeout=5)).ok


async def test_invariant_failure_on_the_device_is_failure(module: Module, station: DeviceServer) -> None:
    await idle(station, "Move")

    async def fault() -> None:
        while station.skills["Move"].state is not State.EXECUTE:
            await asyncio.sleep(0.01)
        await module.devices["Station"].call("SetError", True)

    task = asyncio.create_task(fault())
    result = await module.run(module.skill("Station.Move", Target=30.0, Duration=30.0), timeout=10)
    await task
    assert result.status is Status.FAILURE
    assert "Station.Move stopped" in result.failure_reason
    await module.devices["Station"].call("SetError", False)


async def test_cancelling_run_halts_the_remote_skill(module: Module, station: DeviceServer) -> None:
    await idle(station, "Move")
    run = asyncio.create_task(module.run(module.skill("Station.Move", Target=40.0, Duration=30.0)))
    while station.skills["Move"].state is not State.EXECUTE:
        await asyncio.sleep(0.01)
    run.cancel()
    with pytest.raises(asyncio.CancelledError):
        await run
    assert station.skills["Move"].state in (State.IDLE, State.RESETTING, State.STOPPED)
    assert station.skills["Move"].result == "Halted" or station.skills["Move"].state is State.IDLE


async def test_halt_that_never_completes_times_out_and_the_tree_goes_on(module: Module, station: DeviceServer) -> None:
    await idle(station, "Hang")
    await idle(station, "Count")
    hang = module.skill("Station.Hang")
    hang.halt_timeout = 0.3
    tree = Sequence("S", [
        Fallback("F", [ReactiveSequence("Guard", [module.condition("Station.Counter < 1000000"), hang])]),
        module.skill("Station.Count"),
    ])
    # the condition turns false while Hang runs: the halt of Hang is never confirmed in time
    async def trip() -> None:
        while station.skills["Hang"].state is not State.EXECUTE:
            await asyncio.sleep(0.01)
        station.state.set("Counter", 2000000)

    task = asyncio.create_task(trip())
    t0 = time.perf_counter()
    result = await module.run(tree, timeout=10)
    await task
    assert time.perf_counter() - t0 < 5
    assert any("Station.Hang" in h and "not confirmed" in h for h in result.halt_timeouts), result.halt_timeouts
    assert any(e.path.endswith("Station.Hang") and "not confirmed" in e.reason for e in result.trace)
    assert result.status is Status.FAILURE  # the guard failed; the Fallback had no alternative
    station.state.set("Counter", 0)


async def test_xml_tree_names_remote_skills(module: Module, station: DeviceServer) -> None:
    from opcua_skills.bt.xml import load_xml

    await idle(station, "Move")
    xml = """<root BTCPP_format="4"><BehaviorTree ID="MainTree">
      <Sequence>
        <Station.NoError/>
        <RemoteCondition expression="Station.Position &lt; 99"/>
        <Station.Move Target="{target}" Duration="0.01" Reached="{reached}"/>
      </Sequence></BehaviorTree></root>"""
    bb = Blackboard({"target": 3.0})
    tree = load_xml(xml, module.registry(), bb)
    result = await module.run(tree, blackboard=bb, timeout=10)
    assert result.ok, result
    assert bb["reached"] == 3.0


async def test_remote_skills_and_conditions_take_the_pre_and_post_condition_attributes(
        module: Module, station: DeviceServer) -> None:
    from opcua_skills.bt.xml import load_xml

    await idle(station, "Move")
    xml = """<root BTCPP_format="4"><BehaviorTree ID="MainTree">
      <Sequence>
        <Station.NoError _onSuccess="checked := true"/>
        <Station.Move Target="{target}" Duration="0.01" Reached="{reached}" _skipIf="target &lt; 0"/>
        <Station.Count Count="{count}" _successIf="enough"/>
      </Sequence></BehaviorTree></root>"""
    bb = Blackboard({"target": -1.0, "enough": True})
    tree = load_xml(xml, module.registry(), bb)
    result = await module.run(tree, blackboard=bb, timeout=10)
    assert result.ok, result
    assert bb["checked"] is True
    assert "reached" not in bb and "count" not in bb  # neither skill was started
    assert station.skills["Move"].state is State.IDLE


async def test_leaf_without_connection_fails_at_once(station: DeviceServer) -> None:
    m = Module.connect([station.endpoint])
    await m.start()
    leaf = m.skill("Station.Count")
    await m.close()
    result = await m.run(leaf, timeout=5)
    assert result.status is Status.FAILURE and "lost connection" in result.failure_reason
    assert isinstance(leaf, RemoteSkill)


async def test_close_leaves_no_tasks(station: DeviceServer) -> None:
    before = {t for t in asyncio.all_tasks()}
    async with Module.connect([station.endpoint]) as m:
        assert (await m.run(m.skill("Station.Count"), timeout=5)).ok
    await _assert_no_tasks_left(before)


async def test_close_while_a_lost_client_is_dropped_leaves_none_of_its_tasks(station: DeviceServer) -> None:
    """A close that arrives while the connection throws away the client of a lost link (its
    disconnect in flight) used to leave that client's tasks running: asyncua's supervisor
    waiting on its state queue (the Queue.get seen under load), its watchdogs, its publish loop."""
    before = {t for t in asyncio.all_tasks()}
    conn = Connection(station.endpoint)
    await conn.start()
    conn._lost("the test drops the link")  # what the keep-alive does on a loss
    async with asyncio.timeout(5):
        while conn.client is not None:  # the drop has begun: the old client's disconnect is in flight
            await asyncio.sleep(0)
    await conn.close()
    await _assert_no_tasks_left(before)


async def _orphan_halt_pending(station: DeviceServer, skill: str,
                               *args: float) -> tuple[Module, asyncio.Task[object], asyncio.Task[None]]:
    """``skill`` started on the device by nobody of a new module, which then runs a task that
    adopts (halts) what it does not want: returns once that halt is under way."""
    from asyncua import ua

    from opcua_skills.statemachine import Command

    await idle(station, skill)
    await station.skills[skill].command(Command.START, [ua.Variant(a, ua.VariantType.Double) for a in args])
    async with asyncio.timeout(5):
        while station.skills[skill].state is not State.EXECUTE:
            await asyncio.sleep(0.005)
    m = Module.connect([station.endpoint])
    await m.start()
    spawned: asyncio.Queue[asyncio.Task[None]] = asyncio.Queue()
    spawn = m.spawn

    def spawn_and_tell(work: Any, name: str) -> asyncio.Task[None]:
        task = spawn(work, name)
        spawned.put_nowait(task)
        return task

    m.spawn = spawn_and_tell  # type: ignore[method-assign]
    run = asyncio.create_task(m.run(m.condition("Station.Counter >= 0"), adopt=True, timeout=30))
    # told at once: polling m._background could miss a halt that ends within one poll (it is fast)
    halt = await asyncio.wait_for(spawned.get(), 5)
    assert halt.get_name() == f"halt Station.{skill}"
    return m, run, halt


async def test_close_awaits_the_halt_of_a_skill_left_running(station: DeviceServer) -> None:
    before = {t for t in asyncio.all_tasks()}
    m, run, halt = await _orphan_halt_pending(station, "Move", 40.0, 30.0)
    await m.close()
    assert halt.done() and not halt.cancelled() and m._background == set()
    assert station.skills["Move"].state in (State.RESETTING, State.IDLE)  # halted and reset, not left Execute
    await asyncio.gather(run, return_exceptions=True)
    await _assert_no_tasks_left(before)


async def test_close_cancels_a_halt_that_outlasts_its_bound() -> None:
    from opcua_skills.model import load_device

    # a server of its own: the Hang it is left halting ignores a halt for 10 s
    async with DeviceServer(load_device(STATION_FILE), journal=None) as station:
        m, run, halt = await _orphan_halt_pending(station, "Hang")
        m.close_timeout = 0.2
        t0 = time.monotonic()
        await m.close()
        assert time.monotonic() - t0 < 0.9
        assert halt.cancelled() and m._background == set()
        await asyncio.gather(run, return_exceptions=True)
        await station.skills["Hang"].cancel()  # no 10 s halt on the way out


async def _assert_no_tasks_left(before: set[asyncio.Task[object]]) -> None:
    # cancelled tasks may take a few loop iterations to end: nothing may be left after that
    left: list[asyncio.Task[object]] = []
    for _ in range(100):
        left = [t for t in asyncio.all_tasks() - before if not t.done() and not _server_side(t)]
        if not left:
            break
        await asyncio.sleep(0.05)
    assert left == [], [(t.get_name(), t.get_coro(), [f.f_code.co_filename + ":" + str(f.f_lineno) for f in t.get_stack()]) for t in left]


def _server_side(task: asyncio.Task[object]) -> bool:
    """Tasks of the in-process server (its skill loops create wait_for tasks all the time)."""
    coro = task.get_coro()
    name = getattr(coro, "__qualname__", "")
    frames = task.get_stack()
    return name == "Event.wait" or any("/server/" in f.f_code.co_filename for f in frames)
