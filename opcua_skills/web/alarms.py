"""Latched alarms: what went wrong, where and when, kept until a person acknowledges it.

The source is the devices' OPC UA alarms as the module's client sees them
(``Module.alarms``, from the one event item per connection): :class:`OpcUaAlarmSource` turns
every condition that turns active (or arrives unacknowledged) into one entry of an
:class:`AlarmList`, keeps it in step with the condition's later events (cleared, acknowledged,
confirmed, by whom) and adds where things came to rest: the skills that were running when it
was raised and then stopped or aborted, each with its device's first reading with a unit
("Emergency stop pressed on Safety: Axis.MoveAbsolute stopped at 0.25 m"). The alarm's event
and the skills' notifications come from different servers, so either may arrive first: a run
that ended stopped or aborted up to ``window_s`` before the event came counts (also when its
skill was reset since), and so does a run that began up to ``window_s`` after it.

An entry latches: it stays listed after its condition is gone; it ``needs`` a person while the
condition is unacknowledged, or cleared but unconfirmed. ``acknowledge(id, user)`` calls the
condition's ``Acknowledge`` (then, if it has cleared, ``Confirm``) over OPC UA with the user's
name in the comment; an entry whose condition the server no longer retains is acknowledged
here only.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..client.alarms import Alarm as Condition
from ..client.browse import DeviceHandle
from ..client.module import Module
from ..client.monitor import Change

__all__ = ["Alarm", "AlarmList", "OpcUaAlarmSource"]

MOVING_STATES = ("Starting", "Execute", "Suspending", "Suspended", "Unsuspending", "Stopping", "Holding", "Held",
                 "Unholding", "Completing")
ENDED = {"Stopping": "stopped", "Stopped": "stopped", "Aborting": "aborted", "Aborted": "aborted"}


@dataclass
class Alarm:
    """One occurrence of an alarm: ``source`` (device), ``cause`` (the condition), ``text``."""

    id: int
    t: float
    source: str
    cause: str
    text: str
    severity: int = 0
    active: bool = True
    confirmed: bool = False
    acknowledged_by: str = ""
    acknowledged_at: float | None = None
    #: the condition still retained by its server (this is its current occurrence)
    current: bool = True
    #: the skills running when it was raised, with the last state of their run (how it ended shows in the text)
    running: dict[str, str] = field(default_factory=dict, repr=False)
    what: str = field(default="", repr=False)

    @property
    def key(self) -> str:
        return f"{self.source}.{self.cause}"

    @property
    def needs(self) -> str:
        """What a person still has to do: ``acknowledge``, ``confirm`` (cleared, acknowledged), or ""."""
        if self.acknowledged_at is None:
            return "acknowledge"
        if self.current and not self.active and not self.confirmed:
            return "confirm"
        return ""

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "t": self.t, "source": self.source, "cause": self.cause, "text": self.text,
                "severity": self.severity, "active": self.active, "confirmed": self.confirmed,
                "acknowledged_by": self.acknowledged_by, "acknowledged_at": self.acknowledged_at,
                "needs": self.needs}


class AlarmList:
    """Raised alarms, latched until acknowledged; ``changed`` is called on every change."""

    def __init__(self, changed: Callable[[], None], keep: int = 100) -> None:
        self.alarms: list[Alarm] = []
        self.changed = changed
        self.keep = keep
        self._next = 1

    def add(self, t: float, source: str, cause: str, text: str, severity: int = 0) -> Alarm:
        alarm = Alarm(self._next, t, source, cause, text, severity)
        self._next += 1
        self.alarms.append(alarm)
        del self.alarms[: -self.keep]
        self.changed()
        return alarm

    def get(self, alarm_id: int) -> Alarm:
        """The alarm with this number (KeyError otherwise)."""
        alarm = next((a for a in self.alarms if a.id == alarm_id), None)
        if alarm is None:
            raise KeyError(f"no alarm {alarm_id}")
        return alarm

    def to_json(self) -> list[dict[str, Any]]:
        return [a.to_json() for a in reversed(self.alarms)]


def _reading(dev: DeviceHandle | None) -> str:
    """The device's first numeric state value with a unit, as text ("0.2500 m"), or ""."""
    for var in dev.state.values() if dev is not None else ():
        if var.unit and isinstance(var.current, float | int) and not isinstance(var.current, bool):
            return f"{var.current:.4g} {var.unit}"
    return ""


class OpcUaAlarmSource:
    """Keeps ``alarms`` in step with the module's OPC UA alarms (see the module docstring)."""

    def __init__(self, module: Module, alarms: AlarmList, window_s: float = 1.0) -> None:
        self.module = module
        self.alarms = alarms
        self.window_s = window_s
        self._labels: dict[str, str] = {}  # Device.Skill -> its state's label, as last seen
        self._ended: dict[str, tuple[str, float]] = {}  # Device.Skill -> how and when (monotonic) a run last ended stopped/aborted
        self._current: dict[str, Alarm] = {}  # Device.Condition -> its occurrence now
        self._latched_at: dict[str, float] = {}  # Device.Condition -> when (monotonic) its occurrence now came
        self._acting: dict[str, str] = {}  # Device.Condition -> the dashboard user acknowledging it

    def start(self) -> Callable[[], None]:
        for name, live in self.module.monitor.skills.items():
            if live.state is not None:
                self._labels[name] = live.state.label
        for condition in list(self.module.alarms.alarms.values()):
            self._condition(condition.key, condition)
        return self.module.monitor.listen(self._changed)

    # -- from the module ---------------------------------------------------------------------

    def _changed(self, change: Change) -> None:
        if change.kind == "alarm":
            self._condition(change.key, change.value)
        elif change.kind == "skill" and change.value is not None:
            before, label = self._labels.get(change.key), change.value.label
            now = time.monotonic()
            if label in ENDED and before in MOVING_STATES:
                self._ended[change.key] = (label, now)
            self._labels[change.key] = label
            began = label in MOVING_STATES and before not in MOVING_STATES
            for key, entry in self._current.items():
                if began and entry.active and now - self._latched_at.get(key, -self.window_s) < self.window_s:
                    entry.running.setdefault(change.key, label)  # started as the alarm's event came
                if change.key in entry.running and label in ENDED:
                    entry.running[change.key] = label  # how its run ended, kept after a Reset
            self._retext(change.key.split(".", 1)[0])
        elif change.kind == "state":
            self._retext(change.key.split(".", 1)[0])

    def _condition(self, key: str, condition: Condition | None) -> None:
        entry = self._current.get(key)
        if condition is None:  # no longer retained (or its server is not connected: it stays latched)
            if entry is not None and (entry.acknowledged_at is not None or entry.confirmed):
                entry.current = False
                del self._current[key]
                self._latched_at.pop(key, None)
                self.alarms.changed()
            return
        if entry is None or (condition.active and not entry.active and entry.acknowledged_at is not None):
            if not condition.active and condition.acked:
                return  # an occurrence acknowledged before we saw it: nothing to latch
            if entry is not None:
                entry.current = False
            entry = self.alarms.add(condition.raised_at.timestamp(), condition.device, condition.name, "",
                                    condition.severity)
            entry.what = condition.what
            entry.running = self._running()
            self._current[key] = entry
            self._latched_at[key] = time.monotonic()
        entry.active, entry.confirmed, entry.severity = condition.active, condition.confirmed, condition.severity
        if condition.acked and entry.acknowledged_at is None:
            entry.acknowledged_by = self._acting.get(key) or condition.user or "?"
            entry.acknowledged_at = time.time()
        entry.text = self._text(entry)
        self.alarms.changed()

    def _running(self) -> dict[str, str]:
        """The skills running now, and those whose run ended stopped or aborted within
        ``window_s`` (with how it ended, though they may have been reset since)."""
        now = time.monotonic()
        running = {s: label for s, label in self._labels.items() if label in MOVING_STATES}
        for s, (label, at) in self._ended.items():
            if now - at < self.window_s:
                running.setdefault(s, label)
        return running

    def _retext(self, device: str) -> None:
        for entry in self._current.values():
            if entry.active and any(s.split(".", 1)[0] == device for s in entry.running):
                text = self._text(entry)
                if text != entry.text:
                    entry.text = text
                    self.alarms.changed()

    def _text(self, entry: Alarm) -> str:
        """What, where; then the runs it ended and where their devices came to rest."""
        parts = []
        for skill, label in sorted(entry.running.items()):
            if label not in ENDED:
                continue
            device = skill.split(".", 1)[0]
            at = _reading(self.module.devices.get(device)) if label in ("Stopped", "Aborted") else ""
            parts.append(f"{skill} {ENDED[label]}" + (f" at {at}" if at else ""))
        return f"{entry.what} on {entry.source}" + (": " + "; ".join(parts) if parts else "")

    # -- from a person -----------------------------------------------------------------------

    async def acknowledge(self, alarm_id: int, user: str, settle_s: float = 2.0) -> Alarm:
        """Acknowledge (and, once cleared, confirm) the alarm over OPC UA as ``user`` (the name
        goes into the comment); KeyError for an unknown id, ``ua.UaStatusCodeError`` when the
        server refuses. Idempotent."""
        entry = self.alarms.get(alarm_id)
        view = self.module.alarms
        condition = view.find(entry.key) if self._current.get(entry.key) is entry else None
        if condition is None:  # its server no longer retains it: latched here only
            if entry.acknowledged_at is None:
                entry.acknowledged_by, entry.acknowledged_at = user, time.time()
                entry.current = False
                self.alarms.changed()
            return entry
        comment = f"by {user} on the dashboard"
        self._acting[entry.key] = user
        try:
            if not condition.acked:
                await view.acknowledge(condition, f"acknowledged {comment}")
                condition = await self._settled(entry.key, lambda c: c is None or c.acked, settle_s)
            if condition is not None and not condition.active and not condition.confirmed:
                await view.confirm(condition, f"confirmed {comment}")
                await self._settled(entry.key, lambda c: c is None or c.confirmed, settle_s)
        finally:
            self._acting.pop(entry.key, None)
        if entry.acknowledged_at is None:  # the event has not come back in time
            entry.acknowledged_by, entry.acknowledged_at = user, time.time()
            self.alarms.changed()
        return entry

    async def _settled(self, key: str, done: Callable[[Condition | None], bool], timeout: float) -> Condition | None:
        """The condition once ``done`` holds for it (its event came back), or as it is after ``timeout``."""
        with contextlib.suppress(TimeoutError):
            async with asyncio.timeout(timeout):
                while not done(self.module.alarms.find(key)):
                    await asyncio.sleep(0.01)
        return self.module.alarms.find(key)
