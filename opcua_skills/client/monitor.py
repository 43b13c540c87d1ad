"""Monitor: a module's one live view of its devices, fed by the connections' subscriptions.

Every watched node is subscribed once (``Connection.watch`` keeps one monitored item per node)
and every notification is decoded here once: a skill's ``StateCur`` into a
:class:`~opcua_skills.statemachine.State` kept in its :class:`SkillLive` (with the count of
Starting notifications and when a final state was seen, which a RemoteSkill compares around its
Start call), the other nodes into a :class:`Change` naming what changed. Listeners
(``listen``) get every Change - the module wakes its trees with it, the dashboard logs from it.
A lost connection makes its skills' states unknown (None); every link change (also to and from
``unsure``) is a Change of kind ``link``. The devices' alarms come from the one event item per
connection (``monitor.alarms``, an :class:`~opcua_skills.client.alarms.AlarmView`); each change
of one is a Change of kind ``alarm``.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from asyncua import ua

from ..contract import State, decode_state
from .alarms import Alarm, AlarmView
from .browse import DeviceHandle, SkillHandle
from .connection import Connection, LinkState

__all__ = ["Change", "Monitor", "SkillLive"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Change:
    """One decoded notification.

    ``kind``: ``skill`` (a skill's state; ``value`` a State or None), ``reason`` / ``refusal``
    (a skill's FailureReason / LastRefusal), ``state`` (a device's state variable), ``value``
    (any other watched node), ``link`` (``value`` the connection's LinkState), ``alarm`` (``value``
    the :class:`~opcua_skills.client.alarms.Alarm`, None once it is no longer retained; ``key``
    ``Device.Condition``). ``key``: as
    ``Module.resolve`` names it - ``Device.Skill`` for the first three, ``Device.Var`` (state
    variable or condition), ``Device.Skill.Name`` (parameter or result) - or the connection's name.
    """

    kind: str
    key: str
    value: Any
    connection: Connection = field(repr=False)


@dataclass(eq=False)
class SkillLive:
    """One skill as its subscription shows it."""

    handle: SkillHandle
    state: State | None = None
    #: Starting notifications seen; a RemoteSkill compares it before and after its Start call
    start_epoch: int = 0
    #: perf_counter when a final state (Completed/Stopped/Aborted) was last seen
    final_seen_at: float | None = None
    _waiters: list[asyncio.Future[None]] = field(default_factory=list, repr=False)

    def _set(self, state: State | None) -> None:
        self.state = state
        if state is State.STARTING:
            self.start_epoch += 1
        elif state is not None and state.is_final:
            self.final_seen_at = time.perf_counter()
        waiters, self._waiters = self._waiters, []
        for f in waiters:
            if not f.done():
                f.set_result(None)

    async def changed(self, timeout: float | None = None) -> None:
        """Wait for the next state notification (or connection change)."""
        f: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._waiters.append(f)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(f, timeout)


Listener = Callable[[Change], None]


class Monitor:
    """The live view of a module's devices; see the module docstring."""

    def __init__(self) -> None:
        self.skills: dict[str, SkillLive] = {}
        self._index: dict[Connection, dict[ua.NodeId, tuple[str, str, SkillLive | None]]] = {}
        self._listeners: list[Listener] = []
        self._off: list[Callable[[], None]] = []
        #: the devices' alarms, from the connections' alarm events
        self.alarms = AlarmView(self._alarm)

    def add(self, conn: Connection, devices: Iterable[DeviceHandle]) -> list[ua.NodeId]:
        """Index the devices of one connection; returns the nodes to watch."""
        first = conn not in self._index
        devices = list(devices)
        self.alarms.add(conn, devices)
        index = self._index.setdefault(conn, {})
        for dev in devices:
            for vname, nid in dev.nodes.state.items():
                index[nid] = ("state", f"{dev.name}.{vname}", None)
            for cname, nid in dev.nodes.conditions.items():
                index[nid] = ("value", f"{dev.name}.{cname}", None)
            for handle in dev.skills.values():
                qn = handle.qualified_name
                n = handle.nodes
                live = self.skills[qn] = SkillLive(handle, decode_state(conn.values.get(n.state_cur)))
                for nid in handle.watched_nodes():
                    index.setdefault(nid, ("value", qn, live))
                for name, nid in [*n.parameters.items(), *n.results.items()]:
                    index[nid] = ("value", f"{qn}.{name}", live)
                index[n.state_cur] = ("skill", qn, live)
                index[n.failure_reason] = ("reason", handle.qualified_name, live)
                index[n.last_refusal] = ("refusal", handle.qualified_name, live)
        if first:
            self._off.append(conn.on_change(lambda nid, value: self._changed(conn, index, nid, value)))
            self._off.append(conn.on_state(self._link))
        return list(index)

    def listen(self, fn: Listener) -> Callable[[], None]:
        """Call ``fn(change)`` for every decoded change; returns a function that removes it."""
        self._listeners.append(fn)
        return lambda: self._listeners.remove(fn) if fn in self._listeners else None

    def close(self) -> None:
        """Stop listening to the connections; drop every listener."""
        for off in self._off:
            off()
        self._off.clear()
        self.alarms.close()
        self._listeners.clear()

    def _emit(self, change: Change) -> None:
        for fn in list(self._listeners):
            try:
                fn(change)
            except Exception:  # noqa: BLE001 - a listener must not break the others
                log.exception("monitor listener failed on %s", change)

    def _changed(self, conn: Connection, index: dict[ua.NodeId, tuple[str, str, SkillLive | None]],
                 nid: ua.NodeId, value: Any) -> None:
        kind, key, live = index.get(nid, ("value", conn.name, None))
        if kind == "skill":
            assert live is not None
            value = decode_state(value)
            live._set(value)
        self._emit(Change(kind, key, value, conn))

    def _alarm(self, key: str, alarm: Alarm | None, conn: Connection) -> None:
        self._emit(Change("alarm", key, alarm, conn))

    def _link(self, conn: Connection, state: LinkState) -> None:
        if conn.connected:  # connected, back from unsure, or unsure: the cached states hold
            self._emit(Change("link", conn.name, state, conn))
            return
        for live in {entry[2] for entry in self._index.get(conn, {}).values() if entry[2] is not None}:
            live._set(None)
        self._emit(Change("link", conn.name, state, conn))
