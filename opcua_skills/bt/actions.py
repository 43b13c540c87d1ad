"""BehaviorTree.CPP 4's standard leaves: Script, ScriptCondition, SetBlackboard, UnsetBlackboard,
Sleep and WasEntryUpdated, with its names and ports.

Scripts are in the script language of :mod:`opcua_skills.bt.script`, parsed when the node is
built (ScriptError with the column). A script that fails at tick time (a missing entry, mixed
types) makes the node FAILURE with the error as its reason.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .blackboard import InputPort, convert, is_key_reference
from .clock import wake_later
from .core import FAILURE, RUNNING, SUCCESS, Action, Condition, Status, SyncAction
from .decorators import entry_key
from .errors import BlackboardError, ScriptError
from .script import ScriptPort, truthy

__all__ = ["Script", "ScriptCondition", "SetBlackboard", "Sleep", "UnsetBlackboard", "WasEntryUpdated"]


def _remap(kw: dict[str, Any], **ports: Any) -> dict[str, Any]:
    remap = dict(kw.pop("remap", None) or {})
    remap.update({k: v for k, v in ports.items() if v is not None})
    return remap


class Script(SyncAction):
    """``Script(code="x := 1; y += x")``: run the script, SUCCESS (FAILURE when it fails to run)."""

    __slots__ = ("_code",)
    ports = (InputPort("code", str, description="the script to run"),)

    def __init__(self, code: str | None = None, name: str | None = None,
                 enums: Mapping[str, int] | None = None, **kw: Any) -> None:
        super().__init__(None, name if name is not None else "Script", remap=_remap(kw, code=code), **kw)
        self._code = ScriptPort(self, "code", enums)

    def run(self) -> bool:
        bb = self.require_blackboard()
        try:
            self._code.get(self)(bb)
        except ScriptError as exc:
            self.failure_reason = f"{self.name}: {exc}"
            return False
        return True


class ScriptCondition(Condition):
    """``ScriptCondition(code="battery > 20 && !charging")``: SUCCESS when the script is true."""

    __slots__ = ("_code",)
    ports = (InputPort("code", str, description="a script that returns true or false"),)

    def __init__(self, code: str | None = None, name: str | None = None,
                 enums: Mapping[str, int] | None = None, **kw: Any) -> None:
        super().__init__(None, name if name is not None else "ScriptCondition", remap=_remap(kw, code=code), **kw)
        self._code = ScriptPort(self, "code", enums)

    def evaluate(self) -> Status:
        bb = self.require_blackboard()
        try:
            script = self._code.get(self)
            if truthy(script(bb)):
                self.failure_reason = ""
                return SUCCESS
        except ScriptError as exc:
            self.failure_reason = f"{self.name}: {exc}"
            return FAILURE
        self.failure_reason = f"{self.name}: {script.source} is false"
        return FAILURE


class SetBlackboard(SyncAction):
    """``SetBlackboard(value="42", output_key="answer")``: write ``value`` (a literal, converted to
    the entry's type, or ``{other}`` to copy another entry) into the entry ``output_key``."""

    __slots__ = ()
    ports = (
        InputPort("value", object, description="the value to write (a literal or {key})"),
        InputPort("output_key", object, description="the entry to write: key or {key}"),
    )

    def __init__(self, value: Any = None, output_key: str | None = None, name: str | None = None,
                 **kw: Any) -> None:
        super().__init__(None, name if name is not None else "SetBlackboard",
                         remap=_remap(kw, value=value, output_key=output_key), **kw)
        entry_key(self, "output_key")

    def run(self) -> bool:
        bb = self.require_blackboard()
        key = entry_key(self, "output_key")
        raw = self.remap.get("value")
        if is_key_reference(raw):
            value = self.get_input("value")
        else:
            value = raw
            t = bb.entry_type(key)
            if isinstance(value, str) and t is not None and t not in (str, object):
                try:
                    value = convert(t, value)
                except ValueError as exc:
                    self.failure_reason = f"{self.name}: cannot convert {raw!r} for {key}: {exc}"
                    return False
        try:
            bb.set(key, value)
        except BlackboardError as exc:
            self.failure_reason = f"{self.name}: {exc}"
            return False
        return True


class UnsetBlackboard(SyncAction):
    """``UnsetBlackboard(key="goal")``: remove the value of an entry (its type stays); SUCCESS."""

    __slots__ = ()
    ports = (InputPort("key", str, description="the entry to clear"),)

    def __init__(self, key: str | None = None, name: str | None = None, **kw: Any) -> None:
        super().__init__(None, name if name is not None else "UnsetBlackboard", remap=_remap(kw, key=key), **kw)

    def run(self) -> bool:
        bb = self.require_blackboard()
        bb.unset(entry_key(self, "key"))
        return True


class Sleep(Action):
    """``Sleep(msec=500)``: RUNNING for ``msec`` milliseconds on the node's clock, then SUCCESS."""

    __slots__ = ("_until",)
    ports = (InputPort("msec", float, description="milliseconds to sleep"),)

    def __init__(self, msec: float | None = None, name: str | None = None, **kw: Any) -> None:
        super().__init__(name if name is not None else "Sleep", remap=_remap(kw, msec=msec), **kw)
        self._until = 0.0

    def on_start(self) -> Status:
        ms = float(self.get_input("msec"))
        if ms <= 0:
            return SUCCESS
        self._until = self.clock.now() + ms / 1000.0
        wake_later(self.clock, self.request_tick, ms / 1000.0)
        return RUNNING

    def on_running(self) -> Status:
        return SUCCESS if self.clock.now() >= self._until else RUNNING


class WasEntryUpdated(SyncAction):
    """``WasEntryUpdated(entry="{pose}")``: SUCCESS if the entry was written since this node's
    last tick (or ever, on the first), else FAILURE."""

    __slots__ = ("_seen",)
    ports = (InputPort("entry", object, description="the blackboard entry to watch, {key} or key"),)

    def __init__(self, entry: str | None = None, name: str | None = None, **kw: Any) -> None:
        super().__init__(None, name if name is not None else "WasEntryUpdated", remap=_remap(kw, entry=entry), **kw)
        entry_key(self)
        self._seen = 0

    def run(self) -> bool:
        bb = self.require_blackboard()
        key = entry_key(self)
        seq = bb.sequence_id(key)
        if seq is None or seq == self._seen:
            self.failure_reason = f"{self.name}: {key} was not updated"
            return False
        self._seen = seq
        return True
