"""Helpers for driving the simulated devices through the driver contract (no OPC UA)."""

from __future__ import annotations

import math
from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from opcua_skills.drivers.base import DeviceState, Driver, SkillContext, load_driver
from opcua_skills.model import DeviceSpec, load_device
from opcua_skills.sim import SimClock

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


@dataclass
class Rig:
    """A device file, its state and its started driver, as a server would hold them."""

    spec: DeviceSpec
    state: DeviceState
    driver: Any
    clock: SimClock

    def ctx(self, skill: str, **overrides: Any) -> SkillContext:
        """A SkillContext with the spec's defaults plus ``overrides``, latched into the state."""
        params = {n: p.default for n, p in self.spec.skills[skill].parameters.items()}
        params.update(overrides)
        self.state.update({f"{skill}.{n}": v for n, v in params.items()})
        return SkillContext(skill, params, self.state, self.driver.clock)

    async def run(self, skill: str, **overrides: Any) -> Any:
        return await self.driver.skill_function(skill)(self.ctx(skill, **overrides))

    def holds(self, condition: str) -> bool:
        return self.spec.compiled_conditions()[condition].truth(self.state.values)

    def record(self, probe: Callable[[], float]) -> list[float]:
        """Sample ``probe()`` after every physics step (until the rig stops)."""
        values: list[float] = []
        self.driver.runtime.every_step(lambda: values.append(probe()), 200)
        return values


@asynccontextmanager
async def rig(device: str, clock: SimClock | None = None, **options: Any) -> AsyncIterator[Rig]:
    """Load ``devices/<device>.yaml``, build its driver on an accelerated clock, start, stop."""
    spec = load_device(DEVICES / f"{device}.yaml")
    state = DeviceState(spec)
    clock = clock or SimClock(speed=math.inf)
    cls = load_driver(spec.driver)
    driver: Driver = cls(spec, state, clock, **options)
    await driver.start()
    clock.start()  # the simulated drivers have started it already; the others just use it
    try:
        yield Rig(spec, state, driver, clock)
    finally:
        await driver.stop()
        await clock.stop()
