"""Reconfiguration at run time over OPC UA (issue 6): devices that appear become available to
planning without a restart; a device that disappears has its skills dropped and the planner
uses an alternative."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from opcua_skills.client import Module
from opcua_skills.client.discovery import DiscoveryServer, register_forever
from opcua_skills.client.planning import ModuleFactory, module_library
from opcua_skills.model import ConditionSpec, DeviceSpec, load_device
from opcua_skills.planning import Planner
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(90)]

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


def slide(name: str, duration: float) -> DeviceSpec:
    """A Station under another name whose conditions mean the same as every other slide's."""
    spec = load_device(DEVICES / "station.yaml")
    conditions = {n: ConditionSpec(expr=c.expr, predicate=f"slide.{spec.predicate(n).split('.', 1)[1]}")
                  for n, c in spec.conditions.items()}
    spec = spec.model_copy(update={"device": name, "conditions": conditions})
    spec.skills["Move"].parameters["Duration"].default = duration
    return spec


async def wait_for(predicate: object, timeout: float = 10.0) -> None:
    async with asyncio.timeout(timeout):
        while not predicate():  # type: ignore[operator]
            await asyncio.sleep(0.02)


async def test_the_first_slide_disappears_mid_task_and_the_second_finishes_it() -> None:
    a, b = DeviceServer(slide("SlideA", 3.0)), DeviceServer(slide("SlideB", 0.2))
    await a.start()
    await b.start()
    try:
        for dev in (a, b):
            dev.state.set("Move.Target", 30.0)
        async with Module.connect([a.endpoint, b.endpoint]) as module:
            factory = ModuleFactory(module)
            planner = Planner(module_library(module, factory), factory, ["slide.at_target"])
            run = asyncio.create_task(module.run(planner.build(), timeout=30))
            await wait_for(lambda: a.skills["Move"].state is State.EXECUTE)  # A is first: key order
            await a.stop()  # the device goes away while its skill runs
            result = await run
            assert result.ok, result
            assert b.state["Position"] == 30.0
            assert a.state["Position"] != 30.0
            assert "SlideA.Move" not in planner.library and "SlideB.Move" in planner.library
            assert planner.stats.replans >= 1
    finally:
        await a.stop()
        await b.stop()


async def test_a_device_added_by_endpoint_is_planned_with_without_a_restart() -> None:
    a, b = DeviceServer(slide("SlideA", 0.0)), DeviceServer(slide("SlideB", 0.0))
    await a.start()
    await b.start()
    try:
        b.state.set("Move.Target", 12.0)
        async with Module.connect([a.endpoint]) as module:
            factory = ModuleFactory(module)
            library = module_library(module, factory)
            assert "SlideB.Move" not in library
            version = library.version
            await module.add_endpoint(b.endpoint)
            assert "SlideB.Move" in library and library.version > version
            a.state.set("Error", True)  # SlideA cannot move: its invariant fails
            planner = Planner(library, factory, ["slide.at_target"])
            result = await module.run(planner.build(), timeout=20)
            assert result.ok, result
            assert b.state["Position"] == 12.0
    finally:
        await a.stop()
        await b.stop()


async def test_a_device_that_registers_with_discovery_appears_while_the_module_runs() -> None:
    async with DiscoveryServer() as lds:
        a, b = DeviceServer(slide("SlideA", 0.0)), DeviceServer(slide("SlideB", 0.0))
        await a.start()
        tasks = [asyncio.create_task(register_forever(a, lds.endpoint, period=0.5))]
        try:
            await wait_for(lambda: "urn:opcua-skills:SlideA" in lds.registered())
            async with Module.connect(discovery=lds.endpoint, follow_discovery=0.2) as module:
                library = module_library(module, ModuleFactory(module))
                assert set(module.devices) == {"SlideA"}
                await b.start()
                tasks.append(asyncio.create_task(register_forever(b, lds.endpoint, period=0.5)))
                await wait_for(lambda: "SlideB.Move" in library)
                assert set(module.devices) == {"SlideA", "SlideB"}
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            await a.stop()
            await b.stop()
