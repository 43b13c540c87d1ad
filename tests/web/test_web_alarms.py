"""The dashboard's latched alarms name the runs an alarm stopped, whichever server's
notification comes first: the alarm's (Safety) or the skill's (Station).

Real device servers on 127.0.0.1 with OS ports and a real Module; the alarm list is the
dashboard's, fed by its OPC UA alarm source.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncIterator, Callable
from pathlib import Path

import pytest
import pytest_asyncio

from opcua_skills.client import Module
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State
from opcua_skills.web.alarms import Alarm, AlarmList, OpcUaAlarmSource

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def cell(devices_dir: Path) -> AsyncIterator[tuple[DeviceServer, DeviceServer, Module]]:
    async with DeviceServer(load_device(devices_dir / "station.yaml")) as station, \
            DeviceServer(load_device(devices_dir / "safety.yaml")) as safety:
        async with Module.connect([station.endpoint, safety.endpoint], name="AlarmCell") as m:
            yield station, safety, m


async def until(predicate: Callable[[], object], timeout: float = 5.0) -> None:
    async with asyncio.timeout(timeout):
        while not predicate():
            await asyncio.sleep(0.01)


async def estop(module: Module, alarms: AlarmList) -> Alarm:
    """Press the emergency stop; the dashboard's entry for it, once latched."""
    await module.devices["Safety"].call("TriggerEmergencyStop")
    await until(lambda: any(a.source == "Safety" and a.active and a.current for a in alarms.alarms))
    return next(a for a in reversed(alarms.alarms) if a.source == "Safety")


async def stopped_run(module: Module, station: DeviceServer) -> None:
    """Start Station.Move and stop it once it executes: the module halts it (Stop, then Reset)."""
    run = asyncio.create_task(module.run(module.skill("Station.Move", Target=5.0, Duration=5.0), timeout=10))
    await until(lambda: station.skills["Move"].state is State.EXECUTE)
    run.cancel()
    with pytest.raises(asyncio.CancelledError):
        await run
    await until(lambda: station.skills["Move"].state is State.IDLE)


async def released(module: Module, source: OpcUaAlarmSource, entry: Alarm) -> None:
    """Emergency stop released and acknowledged, and so is the entry (the next test starts clean)."""
    for method in ("ReleaseEmergencyStop", "AcknowledgeSafety"):
        await module.devices["Safety"].call(method)
    await until(lambda: not entry.active)
    await source.acknowledge(entry.id, "tester")
    await until(lambda: module.alarms.find("Safety.EmergencyStop") is None)


@contextlib.asynccontextmanager
async def watching(module: Module, window_s: float) -> AsyncIterator[OpcUaAlarmSource]:
    """An alarm list kept by a source that counts runs within ``window_s`` of an alarm."""
    source = OpcUaAlarmSource(module, AlarmList(lambda: None), window_s=window_s)
    off = source.start()
    try:
        yield source
    finally:
        off()


async def test_a_run_that_begins_just_after_the_alarms_event_and_is_stopped_is_named(
        cell: tuple[DeviceServer, DeviceServer, Module]) -> None:
    """The alarm's event and the skill's notifications come from different servers: when the
    event comes first, a run that begins as it comes and is then stopped is still named."""
    station, _safety, module = cell
    async with watching(module, window_s=10.0) as source:
        entry = await estop(module, source.alarms)
        assert entry.text == "Emergency stop pressed on Safety"  # nothing was running
        await stopped_run(module, station)
        await until(lambda: "Station.Move stopped at" in entry.text)
        assert entry.text == "Emergency stop pressed on Safety: Station.Move stopped at 0 mm", entry.text
        await released(module, source, entry)


async def test_a_run_that_begins_well_after_the_alarm_is_not_named(
        cell: tuple[DeviceServer, DeviceServer, Module]) -> None:
    station, _safety, module = cell
    async with watching(module, window_s=0.2) as source:
        entry = await estop(module, source.alarms)
        await asyncio.sleep(0.3)
        await stopped_run(module, station)
        await asyncio.sleep(0.2)  # its notifications have come
        assert entry.text == "Emergency stop pressed on Safety", entry.text
        await released(module, source, entry)


async def test_a_run_stopped_just_before_the_alarms_event_is_named_though_reset_since(
        cell: tuple[DeviceServer, DeviceServer, Module]) -> None:
    """How the run ended is kept: a Reset between its Stopped and the event does not hide it."""
    station, _safety, module = cell
    async with watching(module, window_s=10.0) as source:
        await stopped_run(module, station)
        await until(lambda: (live := module.monitor.skills["Station.Move"].state) is not None
                    and live.label == "Idle")
        entry = await estop(module, source.alarms)
        assert entry.text == "Emergency stop pressed on Safety: Station.Move stopped at 0 mm", entry.text
        await released(module, source, entry)
