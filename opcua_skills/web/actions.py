"""Actions: what an operator's click does, over OPC UA (the same calls and writes any client uses).

- ``answer(user, device, value)``: an operator panel's answer - write ``Entry``, call ``Confirm()``.
- ``call(user, device, method, args)``: a device method, e.g. the safety base's
  ``TriggerEmergencyStop``, ``ReleaseEmergencyStop``, ``AcknowledgeSafety``.
- ``command(user, skill, command)``: a skill's method ``Reset``, ``Halt``, ``Suspend``,
  ``Resume`` or ``Abort`` (not ``Start``: the tree starts skills).

Every action is written to the event log with the user's name and its outcome. A refusal raises
:class:`ActionRefused` with the server's status (name and description) and the skill's or
device's ``LastRefusal``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Awaitable
from typing import Any, TypeVar

from asyncua import ua
from asyncua.ua.status_codes import get_name_and_doc

from ..client.browse import DeviceHandle
from ..client.connection import ConnectionLost
from ..client.module import Module
from .feed import Feed
from .rights import is_panel

__all__ = ["SKILL_COMMANDS", "ActionRefused", "Actions", "refusal"]

T = TypeVar("T")

SKILL_COMMANDS = ("Reset", "Halt", "Suspend", "Resume", "Abort")


class ActionRefused(Exception):
    """The server (or the dashboard, for a malformed request) refused: ``status`` and ``reason``."""

    def __init__(self, reason: str, status: str = "BadInvalidArgument", http: int = 409) -> None:
        super().__init__(reason)
        self.reason = reason
        self.status = status
        self.http = http


def refusal(exc: ua.UaStatusCodeError, extra: str = "") -> ActionRefused:
    name, doc = get_name_and_doc(exc.code)
    reason = f"{name}: {doc}" + (f" {extra}" if extra else "")
    return ActionRefused(reason, name)


async def _last_refusal(connection: Any, node: ua.NodeId | None) -> str:
    """The server's reason for the refusal just answered (its LastRefusal), or "" if it has none."""
    if node is None:
        return ""
    with contextlib.suppress(Exception):
        return str(await connection.read(node) or "").strip()
    return ""


class Actions:
    """The operator's actions on one module, logged to ``feed`` (see the module docstring)."""

    def __init__(self, module: Module, feed: Feed) -> None:
        self.module = module
        self.feed = feed

    def device(self, name: str) -> DeviceHandle:
        dev = self.module.devices.get(name)
        if dev is None:
            raise ActionRefused(f"no device {name!r}", http=404)
        return dev

    def _log(self, user: str, source: str, text: str) -> None:
        self.feed.add("action", source, text, user)

    async def _attempt(self, user: str, source: str, what: str, action: Awaitable[T], connection: Any,
                       last_refusal: ua.NodeId | None, hint: str = "", done: str | None = None) -> T:
        """Run ``action`` on the server and log what came of it (``done``, by default ``what``); raise
        ActionRefused with the server's status and its LastRefusal (then ``hint``) when it refused."""
        try:
            out = await action
        except ua.UaStatusCodeError as exc:
            why = await _last_refusal(connection, last_refusal)
            refused = refusal(exc, " ".join(part for part in (f"- {why}" if why else "", hint) if part))
            self._log(user, source, f"{what} refused: {refused.reason}")
            raise refused from None
        except ConnectionLost as exc:
            self._log(user, source, f"{what} not delivered: {exc}")
            raise ActionRefused(str(exc), "BadNotConnected", http=503) from None
        self._log(user, source, done or what)
        return out

    async def answer(self, user: str, device: str, value: Any) -> None:
        """Answer the panel's waiting request with ``value``: write Entry, call Confirm()."""
        dev = self.device(device)
        if not is_panel(dev):
            raise ActionRefused(f"{device} is not an operator panel", http=404)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            self._log(user, device, f"answer {value!r} refused: not a finite number")
            raise ActionRefused(f"the answer must be a finite number, not {value!r}", "BadTypeMismatch", http=400)
        entry = dev.state["Entry"]
        unit = f" {entry.unit}" if entry.unit else ""
        allowed = f"(allowed {entry.range[0]:g} to {entry.range[1]:g}{unit})" if entry.range else ""

        async def write_and_confirm() -> None:
            await dev.connection.write(entry.nodeid, ua.Variant(float(value), ua.VariantType.Double))
            await dev.call("Confirm")

        await self._attempt(user, device, f"answer {value:g}{unit}", write_and_confirm(), dev.connection,
                            dev.last_refusal, allowed, done=f"answered {value:g}{unit}")

    async def call(self, user: str, device: str, method: str, args: list[Any] | None = None) -> list[Any]:
        """Call a device method with plain arguments; returns its outputs."""
        dev = self.device(device)
        if method not in dev.methods:
            raise ActionRefused(f"{device} has no method {method!r}", http=404)
        args = list(args or [])
        what = f"{method}({', '.join(repr(a) for a in args)})"
        return await self._attempt(user, device, what, dev.call(method, *args), dev.connection, dev.last_refusal)

    async def command(self, user: str, skill: str, command: str) -> None:
        """Call one of the skill's methods in SKILL_COMMANDS."""
        handle = self.module.skills.get(skill)
        if handle is None:
            raise ActionRefused(f"no skill {skill!r}", http=404)
        if command not in SKILL_COMMANDS or command not in handle.nodes.methods:
            raise ActionRefused(f"{skill}: {command!r} is not one of {', '.join(SKILL_COMMANDS)}", http=400)
        nodes = handle.nodes
        await self._attempt(user, skill, command, handle.connection.call(nodes.root, nodes.methods[command]),
                            handle.connection, nodes.last_refusal)
