"""Simulation: simulated time (SimClock), pybullet worlds, the simulated machines, kinematics.

``SimClock`` steps simulated time at a fixed dt, in real time or accelerated; ``SimWorld`` is one
pybullet DIRECT client; ``SimRuntime`` ties a device's world and callbacks to a clock.
"""

from .clock import CONTROL, PHYSICS, SAMPLE, SimClock, parse_speed
from .runtime import SimRuntime, choose_clock
from .world import SimWorld, quiet_stdout

__all__ = [
    "CONTROL",
    "PHYSICS",
    "SAMPLE",
    "SimClock",
    "SimRuntime",
    "SimWorld",
    "choose_clock",
    "parse_speed",
    "quiet_stdout",
]
