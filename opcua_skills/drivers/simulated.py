"""The base of drivers whose device lives in its own pybullet world, stepped by a SimClock.

A simulated driver types its device file's ``sim:`` block with a :class:`SimSpec` subclass
(``sim_spec``): every key, its type and its default in one place. ``load_device`` validates the
block against it, so a misspelled key fails at load with the file and line; the driver reads
``self.sim``'s fields.

``build_model(world, sim)`` builds the device's bodies in a world the way ``start`` does and
names the parts a device file's ``picture:`` block may drive (``model_joints``,
``model_bodies``); the dashboard's picture (``web/render.py``) calls it on a world of its own.

Lifecycle: ``start()`` opens the device's world, lets the driver ``build`` its bodies in it,
runs ``_control`` every simulation step and ``sample`` every ``sample_period`` (seconds of
simulated time), publishes a first sample and acquires the clock; ``stop()`` undoes that and
calls ``unbuild``. A driver overrides those four hooks, not ``start``/``stop``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, ClassVar

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..model import DeviceSpec
from ..sim.clock import CONTROL, SAMPLE, parse_speed
from ..sim.models import DeviceModel
from ..sim.runtime import SimRuntime
from ..sim.world import SimWorld
from .base import DeviceState, Driver

__all__ = ["SimSpec", "SimulatedDriver"]

class SimSpec(BaseModel):
    """The ``sim:`` keys every simulated device has; drivers add their own in a subclass."""

    model_config = ConfigDict(extra="forbid")

    speed: float | str = Field(default=1.0, description='1.0 real time, a factor, or "max" (as fast as possible)')
    dt: float = Field(default=1.0 / 240.0, gt=0, description="simulation step (s)")
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    gui: bool = Field(default=False, description="show pybullet's window")
    sample_period_s: float = Field(default=0.01, gt=0, description="state variables follow the simulation at this period")

    @field_validator("speed")
    @classmethod
    def _speed(cls, value: float | str) -> float | str:
        parse_speed(value)  # ValueError names what is wrong
        return value

    @field_validator("dt", "sample_period_s")
    @classmethod
    def _finite(cls, value: float) -> float:
        if not math.isfinite(value):
            raise ValueError(f"must be a finite number, not {value}")
        return value


class SimulatedDriver(Driver):
    """``clock``: a SimClock to share (tests pass an accelerated one), else one from ``spec.sim``;
    ``sim`` overrides keys of ``spec.sim``. Skills and timeouts run on ``self.clock``."""

    sim_spec: ClassVar[type[SimSpec]] = SimSpec
    model_joints: ClassVar[Mapping[str, str]] = {}
    """The joint groups of ``build_model``'s model (name -> what it is), for ``picture: joints``."""
    model_bodies: ClassVar[Mapping[str, str]] = {}
    """Its movable bodies (name -> what it is), for ``picture: poses``."""

    @classmethod
    def build_model(cls, world: SimWorld, sim: Any) -> DeviceModel | None:
        """Build the device's bodies in ``world`` as ``start`` does (``sim``: this driver's
        validated ``sim_spec``); None for a driver without a model."""
        return None

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: object | None = None, *,
                 sim: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, state, None)
        self.sim = self.sim_spec.model_validate({**spec.sim, **(sim or {})})
        self.runtime = SimRuntime(self.sim.model_dump(), clock)
        self.sim_clock = self.runtime.clock  # typed as SimClock (dt, lag), the same as self.clock
        self.clock = self.sim_clock
        self.sample_period: float = self.sim.sample_period_s

    # -- lifecycle (the hooks below are what a driver overrides) -----------------------------

    async def start(self) -> None:
        """Open the world, ``build`` in it, schedule ``_control`` and ``sample``, sample once,
        acquire the clock."""
        self.build(self.runtime.open_world())
        self.runtime.every_step(self._control, CONTROL)
        self.runtime.every(self.sample_period, self.sample, SAMPLE)
        self.sample()
        self.runtime.start()

    async def stop(self) -> None:
        """Remove the step callbacks, disconnect the world, release the clock, then ``unbuild``."""
        await self.runtime.stop()
        self.unbuild()

    def build(self, world: SimWorld) -> None:
        """Build the device's bodies in ``world`` and keep what the driver needs of them."""

    def unbuild(self) -> None:
        """Forget what ``build`` kept (the world is gone)."""

    def _control(self) -> None:
        """Every simulation step, before the world steps: command the device."""

    def sample(self) -> None:
        """Every ``sample_period``: publish the measured values to the state."""

    def _publish(self, values: Mapping[str, Any]) -> None:
        """Update the state with those of ``values`` that differ from it (listeners hear once)."""
        current = self.state.values
        changed = {k: v for k, v in values.items() if current.get(k) != v}
        if changed:
            self.state.update(changed)
