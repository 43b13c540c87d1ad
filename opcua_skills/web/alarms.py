"""Latched alarms: what went wrong, where and when, kept until a person acknowledges it.

The source is one small adapter, :class:`StateAlarmSource`, that raises an alarm from the
devices' published state: a Boolean state variable ``EmergencyStop`` turning true (naming the
devices whose skills it stopped, at their first state value with a unit, e.g. a position) and
``Error`` turning true (with the device's ``ErrorText``). It is the only part to swap once the
servers publish OPC UA alarm events. :class:`AlarmList` latches: an alarm stays listed after
its cause cleared (``active`` false) until ``acknowledge(id, user)``.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from ..client.browse import DeviceHandle
from ..client.module import Module
from ..client.monitor import Change

__all__ = ["Alarm", "AlarmList", "StateAlarmSource"]

MOVING_STATES = ("Starting", "Execute", "Suspending", "Suspended", "Unsuspending", "Stopping")


@dataclass
class Alarm:
    """One alarm: ``source`` (device), ``cause`` (the variable that raised it), ``text``."""

    id: int
    t: float
    source: str
    cause: str
    text: str
    active: bool = True
    acknowledged_by: str = ""
    acknowledged_at: float | None = None

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class AlarmList:
    """Raised alarms, latched until acknowledged; ``changed`` is called on every change."""

    def __init__(self, changed: Callable[[], None], keep: int = 100) -> None:
        self.alarms: list[Alarm] = []
        self.changed = changed
        self.keep = keep
        self._next = 1

    def raise_(self, source: str, cause: str, text: str) -> Alarm:
        alarm = Alarm(self._next, time.time(), source, cause, text)
        self._next += 1
        self.alarms.append(alarm)
        del self.alarms[: -self.keep]
        self.changed()
        return alarm

    def clear(self, source: str, cause: str) -> None:
        """The cause is gone: the alarm stays until acknowledged."""
        for a in self.alarms:
            if a.active and a.source == source and a.cause == cause:
                a.active = False
                self.changed()

    def acknowledge(self, alarm_id: int, user: str) -> Alarm:
        """Acknowledge one alarm (KeyError for an unknown id); idempotent."""
        alarm = next((a for a in self.alarms if a.id == alarm_id), None)
        if alarm is None:
            raise KeyError(f"no alarm {alarm_id}")
        if alarm.acknowledged_at is None:
            alarm.acknowledged_by, alarm.acknowledged_at = user, time.time()
            self.changed()
        return alarm

    def to_json(self) -> list[dict[str, Any]]:
        return [a.to_json() for a in reversed(self.alarms)]


def _reading(dev: DeviceHandle) -> str:
    """The device's first numeric state value with a unit, as text ("0.2500 m"), or ""."""
    for var in dev.state.values():
        if var.unit and isinstance(var.current, float | int) and not isinstance(var.current, bool):
            return f"{var.current:.4g} {var.unit}"
    return ""


class StateAlarmSource:
    """Raises and clears alarms in ``alarms`` from the module's state notifications."""

    def __init__(self, module: Module, alarms: AlarmList) -> None:
        self.module = module
        self.alarms = alarms
        self._moving: dict[str, str] = {}  # device -> skill in a moving state, as last seen
        self._stop: tuple[Alarm, str, dict[str, str]] | None = None  # the last e-stop alarm, its device, what it stopped

    def start(self) -> Callable[[], None]:
        for dev in self.module.devices.values():
            for var in ("EmergencyStop", "Error"):
                if var in dev.state and dev.state[var].current is True:
                    self._raise(dev, var)
        return self.module.monitor.listen(self._changed)

    def _changed(self, change: Change) -> None:
        if change.kind == "skill":
            device = change.key.split(".", 1)[0]
            if change.value is not None and change.value.label in MOVING_STATES[:-1]:
                self._moving[device] = change.key
            elif change.value is not None and change.value.label != "Stopping":
                self._moving.pop(device, None)
            return
        if change.kind != "state":
            return
        device, _, var = change.key.partition(".")
        if self._stop is not None and self._stop[0].active and device in self._stop[2] and device not in self._moving:
            alarm, source, stopped = self._stop  # a stopped device comes to rest: say where
            text = self._stop_text(source, stopped)
            if text != alarm.text:
                alarm.text = text
                self.alarms.changed()
        if not isinstance(change.value, bool):
            return
        dev = self.module.devices.get(device)
        if dev is None or var not in ("EmergencyStop", "Error"):
            return
        if change.value:
            self._raise(dev, var)
        else:
            self.alarms.clear(dev.name, var)

    def _raise(self, dev: DeviceHandle, var: str) -> None:
        if var == "Error":
            text_var = dev.state.get("ErrorText")
            why = str(text_var.current or "").strip() if text_var is not None else ""
            at = _reading(dev)
            self.alarms.raise_(dev.name, var, f"{dev.name} fault" + (f": {why}" if why else "")
                               + (f" at {at}" if at else ""))
            return
        stopped = dict(self._moving)
        self._stop = (self.alarms.raise_(dev.name, var, self._stop_text(dev.name, stopped)), dev.name, stopped)

    def _stop_text(self, source: str, stopped: dict[str, str]) -> str:
        parts = []
        for name, skill in sorted(stopped.items()):
            other = self.module.devices.get(name)
            at = _reading(other) if other is not None else ""
            parts.append(f"{skill} stopped" + (f" at {at}" if at else ""))
        return f"emergency stop pressed on {source}" + (": " + "; ".join(parts) if parts else "")
