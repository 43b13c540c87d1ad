"""The orchestrator's view of the devices' alarms: one event item per connection on the Server
object, the active alarms per device, and failure reasons that name them (the Station's
``Fault`` alarm, raised by ``SetError(True)``, cleared by its ``Reset`` method)."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest
import pytest_asyncio

from opcua_skills.bt import Status
from opcua_skills.client import Module
from opcua_skills.client.monitor import Change
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import Command, State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]

FAULT = "Fault (severity 700): The station reports an error on Station"


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def module(station: DeviceServer) -> AsyncIterator[Module]:
    async with Module.connect([station.endpoint]) as m:
        yield m


async def until(predicate: object, timeout: float = 5.0) -> None:
    async with asyncio.timeout(timeout):
        while not predicate():  # type: ignore[operator]
            await asyncio.sleep(0.01)


async def clean(station: DeviceServer, module: Module) -> None:
    """No fault, every skill Idle, the alarm gone from the view (tests share one server)."""
    station.state.set("Error", False)
    await until(lambda: not module.alarms.active("Station"))
    alarm = module.alarms.find("Station.Fault")
    if alarm is not None and not alarm.acked:
        await module.alarms.acknowledge(alarm)
        await until(lambda: (a := module.alarms.find("Station.Fault")) is None or a.acked)
    alarm = module.alarms.find("Station.Fault")
    if alarm is not None:
        await module.alarms.confirm(alarm)
    await until(lambda: module.alarms.find("Station.Fault") is None)
    for rt in station.skills.values():
        if rt.state.is_final:
            await rt.command(Command.RESET)


async def test_an_alarm_present_before_connecting_is_known_after_start(station: DeviceServer) -> None:
    station.state.set("Error", True)
    await until(lambda: station.alarms.alarms["Fault"].active)
    async with Module.connect([station.endpoint]) as m:
        # ConditionRefresh after the event item was created: no event needed after the start
        assert [str(a) for a in m.alarms.active("Station")] == [FAULT]
        station.state.set("Error", False)
        await until(lambda: not m.alarms.active())
        await clean(station, m)


async def test_one_event_item_per_connection_and_alarm_changes_reach_the_listeners(
        module: Module, station: DeviceServer) -> None:
    seen: list[Change] = []
    off = module.monitor.listen(lambda c: seen.append(c) if c.kind == "alarm" else None)
    try:
        sessions = station.server.iserver.subscription_service.subscriptions.values()
        event_items = [(node, len(mids)) for s in sessions for node, mids in s.monitored_item_srv._monitored_events.items()]
        assert event_items == [(station.server.nodes.server.nodeid, 1)]  # one item, on the Server object
        await module.devices["Station"].call("SetError", True)
        await until(lambda: module.alarms.active("Station"))
        alarm = module.alarms.active("Station")[0]
        assert (alarm.key, alarm.severity, alarm.acked, alarm.confirmed) == ("Station.Fault", 700, False, False)
        await module.alarms.acknowledge(alarm, "seen")
        await until(lambda: module.alarms.active("Station")[0].acked)
        await module.devices["Station"].call("Reset")  # the station's reset clears the fault
        await until(lambda: not module.alarms.active("Station"))
        cleared = module.alarms.find("Station.Fault")
        assert cleared is not None and (cleared.active, cleared.acked, cleared.confirmed) == (False, True, False)
        await module.alarms.confirm(cleared)
        await until(lambda: module.alarms.find("Station.Fault") is None)  # Retain false: gone
        assert [c.key for c in seen] == ["Station.Fault"] * 4
        assert seen[-1].value is None and seen[0].value.active
    finally:
        off()
        await clean(station, module)


async def test_a_skill_stopped_by_a_fault_names_the_alarm_in_its_failure_reason(
        module: Module, station: DeviceServer) -> None:
    move = module.skill("Station.Move", Target=5.0, Duration=5.0)
    run = asyncio.create_task(module.run(move, timeout=10))
    await until(lambda: station.skills["Move"].state is State.EXECUTE)
    await module.devices["Station"].call("SetError", True)
    result = await run
    assert result.status is Status.FAILURE
    assert result.failure_reason == f"Station.Move stopped: {FAULT} (NoError is false)", result.failure_reason
    await clean(station, module)


async def test_a_stopped_run_a_refused_start_and_a_false_condition_name_the_active_alarm(
        module: Module, station: DeviceServer) -> None:
    await module.devices["Station"].call("SetError", True)
    await until(lambda: module.alarms.active("Station"))
    result = await module.run(module.skill("Station.Count"), timeout=5)
    assert result.failure_reason == f"Station.Count stopped: {FAULT} (NoError is false)"
    # a Target out of range: the Start is refused, the reason says why and names the alarm
    result = await module.run(module.skill("Station.Move", Target=500.0), timeout=5)
    assert result.failure_reason.startswith("Station.Move.Start refused (Bad"), result.failure_reason
    assert result.failure_reason.endswith(f"; active alarm: {FAULT}"), result.failure_reason
    result = await module.run(module.condition("Station.NoError"), timeout=5)
    assert result.failure_reason == f"Station.NoError is false (active alarm: {FAULT})"
    await clean(station, module)


async def test_a_lost_connection_forgets_its_alarms_and_the_refresh_brings_them_back(
        module: Module, station: DeviceServer) -> None:
    await module.devices["Station"].call("SetError", True)
    await until(lambda: module.alarms.active("Station"))
    conn = module.devices["Station"].connection
    conn._lost("test: cut")
    assert not module.alarms.active()
    await until(lambda: module.alarms.active("Station"))  # re-sent by ConditionRefresh after the reconnect
    assert str(module.alarms.active("Station")[0]) == FAULT
    await clean(station, module)
