"""The base of drivers whose device lives in its own pybullet world, stepped by a SimClock."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..model import DeviceSpec
from ..sim.runtime import SimRuntime
from .base import DeviceState, Driver

__all__ = ["SimulatedDriver"]


class SimulatedDriver(Driver):
    """``clock``: a SimClock to share (tests pass an accelerated one), else one from ``spec.sim``;
    ``sim`` overrides keys of ``spec.sim``. Skills and timeouts run on ``self.clock``."""

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: object | None = None, *,
                 sim: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, state, None)
        self.sim_options: dict[str, Any] = {**spec.sim, **(sim or {})}
        self.runtime = SimRuntime(self.sim_options, clock)
        self.sim_clock = self.runtime.clock  # typed as SimClock (dt, lag), the same as self.clock
        self.clock = self.sim_clock
