"""Safety base driver: an emergency stop that must be released and acknowledged.

State ``EmergencyStop`` (pressed, latched), ``Acknowledged``, ``TripCount``, ``LastTrip``;
condition ``SafetyOk`` (predicate ``safety.ok``) = ``not EmergencyStop and Acknowledged``.

The buttons are device methods, because a button is a command, not a task with pre- and
postconditions: ``TriggerEmergencyStop()`` (SafetyOk false at once), ``ReleaseEmergencyStop()``
and ``AcknowledgeSafety()`` (refused with ``BadInvalidState`` while the stop is pressed).
Acknowledging is also the skill ``Acknowledge`` (pre ``EStopReleased``, post ``SafetyOk``), so
BT composition and backchaining can restore ``safety.ok`` once the stop has been released.
Python: ``trip(reason)``, ``release()``, ``acknowledge_now()``.

Clock: the one given (a ``SimClock`` in a simulated cell), or a WallClock; no physics here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

from ..model import DeviceSpec
from .base import DeviceState, Driver, MethodRefused, SkillClock, SkillContext, SkillFailure

__all__ = ["DRIVER", "SafetyBase"]


class SafetyBase(Driver):
    """The driver behind ``devices/safety.yaml`` (see the module docstring)."""

    requires: ClassVar[Mapping[str, str]] = {"EmergencyStop": "Boolean", "Acknowledged": "Boolean", "TripCount": "UInt32", "LastTrip": "String"}

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: SkillClock | None = None) -> None:
        super().__init__(spec, state, clock)
        self.acknowledge_s = float(self.options.get("acknowledge_s", 0.2))

    @property
    def ok(self) -> bool:
        return not self.state["EmergencyStop"] and bool(self.state["Acknowledged"])

    def trip(self, reason: str = "emergency stop pressed") -> None:
        """Press the emergency stop."""
        self.state.update({
            "EmergencyStop": True,
            "Acknowledged": False,
            "TripCount": int(self.state["TripCount"]) + 1,
            "LastTrip": reason,
        })

    def release(self) -> None:
        """Release the emergency stop (it still needs acknowledging)."""
        self.state.set("EmergencyStop", False)

    def acknowledge_now(self) -> None:
        """Acknowledge; raises MethodRefused while the emergency stop is pressed."""
        if self.state["EmergencyStop"]:
            raise MethodRefused("release the emergency stop before acknowledging", "BadInvalidState")
        self.state.set("Acknowledged", True)

    async def trigger_emergency_stop(self) -> None:
        """Device method ``TriggerEmergencyStop``."""
        self.trip()

    async def release_emergency_stop(self) -> None:
        """Device method ``ReleaseEmergencyStop``."""
        self.release()

    async def acknowledge_safety(self) -> None:
        """Device method ``AcknowledgeSafety``."""
        self.acknowledge_now()

    async def acknowledge(self, ctx: SkillContext) -> None:
        """Skill ``Acknowledge``: takes ``options.acknowledge_s``; fails if the stop is pressed."""
        if self.state["EmergencyStop"]:
            raise SkillFailure("the emergency stop is still pressed")
        await ctx.sleep(self.acknowledge_s)
        if self.state["EmergencyStop"]:
            raise SkillFailure("the emergency stop was pressed again while acknowledging")
        self.state.set("Acknowledged", True)


DRIVER = SafetyBase
