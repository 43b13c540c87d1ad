"""Module: the orchestrator's asyncio API over the devices of one module.

::

    async with Module.connect(["opc.tcp://127.0.0.1:4841/", ...]) as module:   # or discovery=URL
        tree = Fallback("Task", [module.skill("Station.Move", Target=5.0), module.skill("Other.Move", Target=5.0)])
        result = await module.run(tree)          # RunResult: status, failure_reason, trace, timing
        print(result, *result.trace, sep="\\n")

On entry every endpoint is connected (in parallel), browsed by names into device handles
(``module.devices``, ``module.skills["Dev.Skill"]``, ``module.conditions["Dev.Cond"]``) and
subscribed: skill states, results, reasons, conditions, state variables and parameters, each
node once, and the server's alarm events (one event item on its Server object), decoded once by
``module.monitor`` (the live view the leaves and the dashboard read; ``module.alarms`` the
active alarms per device, named in the failure reasons of skills and conditions).
Every data change and every connection change wakes the running trees. Connections reconnect by
themselves; after a reconnect the handles stay valid (NodeIds are stable strings). On exit every
running tree is halted, the module's background work (``spawn``: the halts of skills left
running) is awaited for up to ``close_timeout`` s and cancelled after, every connection closed,
no task is left behind.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import time
from collections.abc import Callable, Coroutine, Iterable, Mapping, Sequence
from typing import Any

from asyncua import ua

from ..bt.blackboard import Blackboard
from ..bt.btlog import BtLogWriter
from ..bt.core import Node
from ..bt.groot2 import Groot2Publisher
from ..bt.xml import NodeRegistry
from ..security.config import SecurityConfig
from ..server.device import DeviceServer
from .alarms import AlarmView
from .browse import ConditionHandle, DeviceHandle, SkillHandle, browse_devices
from .composite import CompositeSkill, publish
from .connection import Connection, LinkState
from .monitor import Change, Monitor
from .remote import RemoteCondition, RemoteSkill, remote_skill_class
from .ticker import RunResult, TickLoop
from .xmltrees import module_registry

__all__ = ["Module"]

log = logging.getLogger(__name__)


class Module:
    """Connections, device handles and tree runs of one module orchestrator."""

    def __init__(self, endpoints: Iterable[str] = (), *, discovery: str | None = None, name: str = "Module",
                 connect_timeout: float = 5.0, follow_discovery: float | None = None,
                 **connection_options: Any) -> None:
        self.name = name
        self.endpoints = list(endpoints)
        self.discovery = discovery
        self.connect_timeout = connect_timeout
        self.connection_options = connection_options
        self.connections: dict[str, Connection] = {}
        self.devices: dict[str, DeviceHandle] = {}
        self.skills: dict[str, SkillHandle] = {}
        self.conditions: dict[str, ConditionHandle] = {}
        self.monitor = Monitor()
        self._leaf_classes: dict[str, type[RemoteSkill]] = {}
        self._loops: set[TickLoop] = set()
        self._unsubscribe: list[Any] = []
        self._published: list[Any] = []
        self._topology: list[Callable[[], None]] = []
        self.follow_discovery = follow_discovery
        self._follower: asyncio.Task[None] | None = None
        #: monotonic time each lost connection was lost (removed when it is back)
        self.lost_at: dict[Connection, float] = {}
        #: how long close() waits for background work (``spawn``) before it cancels it
        self.close_timeout = 5.0
        self._background: set[asyncio.Task[None]] = set()

    @classmethod
    def connect(cls, endpoints: Iterable[str] | str = (), **kw: Any) -> Module:
        """A module for these endpoints; use ``async with`` (or ``await module.start()``)."""
        if isinstance(endpoints, str):
            endpoints = [endpoints]
        return cls(endpoints, **kw)

    async def __aenter__(self) -> Module:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # -- lifecycle ---------------------------------------------------------------------------

    async def start(self) -> None:
        """Connect every endpoint (and the discovery server's), browse and subscribe."""
        endpoints = list(self.endpoints)
        if self.discovery:
            from .discovery import find_endpoints

            for ep in await find_endpoints(self.discovery, timeout=self.connect_timeout):
                if ep not in endpoints:
                    endpoints.append(ep)
        try:
            await asyncio.gather(*(self.add_endpoint(ep) for ep in endpoints))
        except BaseException:
            await self.close()
            raise
        self._order_by(endpoints)
        if self.discovery and self.follow_discovery:
            self._follower = asyncio.create_task(self._follow(self.discovery, self.follow_discovery),
                                                 name=f"{self.name}: follow discovery")

    def _order_by(self, endpoints: Sequence[str]) -> None:
        """Devices, skills and conditions in the order of their endpoints (the cell file's order),
        not in the order their servers happened to answer."""
        rank = {ep: i for i, ep in enumerate(endpoints)}
        devices = sorted(self.devices.values(), key=lambda d: rank.get(d.endpoint, len(rank)))
        self.devices = {d.name: d for d in devices}
        self.skills = {s.qualified_name: s for d in devices for s in d.skills.values()}
        self.conditions = {c.qualified_name: c for d in devices for c in d.conditions.values()}

    async def _follow(self, url: str, period: float) -> None:
        """Ask the discovery server every ``period`` seconds and add the servers that appeared."""
        from .discovery import find_endpoints

        while True:
            await asyncio.sleep(period)
            try:
                found = await find_endpoints(url, timeout=self.connect_timeout)
            except (OSError, TimeoutError, ConnectionError, ua.UaError) as exc:
                log.info("%s: discovery at %s did not answer: %s", self.name, url, exc)
                continue
            for ep in found:
                if ep not in self.connections:
                    try:
                        await self.add_endpoint(ep)
                    except (OSError, TimeoutError, ConnectionError, ua.UaError, ValueError) as exc:
                        log.warning("%s: could not add %s: %s", self.name, ep, exc)
                        self.connections.pop(ep, None)

    @property
    def alarms(self) -> AlarmView:
        """The devices' alarms (OPC UA conditions), as their servers' events say."""
        return self.monitor.alarms

    def on_topology(self, fn: Callable[[], None]) -> Callable[[], None]:
        """Call ``fn()`` when devices appear (a new endpoint) or a connection is lost or back;
        returns a function that removes it."""
        self._topology.append(fn)
        return lambda: self._topology.remove(fn) if fn in self._topology else None

    def _topology_changed(self) -> None:
        for fn in list(self._topology):
            fn()

    async def add_endpoint(self, endpoint: str) -> list[DeviceHandle]:
        """Connect one more server (idempotent) and add its devices; returns them."""
        if endpoint in self.connections:
            conn = self.connections[endpoint]
            return [d for d in self.devices.values() if d.connection is conn]
        conn = Connection(endpoint, **self.connection_options)
        self.connections[endpoint] = conn
        await conn.start(self.connect_timeout)
        devices = await browse_devices(conn)
        for dev in devices:
            if dev.name in self.devices:
                raise ValueError(f"device {dev.name} is served twice ({self.devices[dev.name].endpoint}, {endpoint})")
            conn.name = dev.name if len(devices) == 1 else f"{endpoint}"
            self.devices[dev.name] = dev
            for s in dev.skills.values():
                self.skills[s.qualified_name] = s
            for c in dev.conditions.values():
                self.conditions[c.qualified_name] = c
        if not self._unsubscribe:
            self._unsubscribe.append(self.monitor.listen(self._changed))
        await conn.watch_now(self.monitor.add(conn, devices))
        await self.monitor.alarms.watch(conn)
        self._topology_changed()
        return devices

    async def close(self) -> None:
        """Halt running trees, withdraw published skills, close every connection."""
        if self._follower is not None:
            self._follower.cancel()
            await asyncio.gather(self._follower, return_exceptions=True)
            self._follower = None
        for loop in list(self._loops):
            await loop.halt()
        await self._end_background()
        for pub in reversed(self._published):
            await pub.stop()
        self._published.clear()
        for un in self._unsubscribe:
            un()
        self._unsubscribe.clear()
        self.monitor.close()
        await asyncio.gather(*(c.close() for c in self.connections.values()), return_exceptions=True)

    def spawn(self, work: Coroutine[Any, Any, None], name: str) -> asyncio.Task[None]:
        """Run ``work`` in the background, owned by the module: ``close()`` awaits it (for up to
        ``close_timeout`` s, while the connections are still open) and cancels it after."""
        task = asyncio.get_running_loop().create_task(work, name=name)
        self._background.add(task)
        task.add_done_callback(self._background.discard)
        return task

    async def _end_background(self) -> None:
        if not self._background:
            return
        _done, pending = await asyncio.wait(set(self._background), timeout=self.close_timeout)
        for task in pending:
            log.warning("%s: cancelled on close, not done within %g s", task.get_name(), self.close_timeout)
            task.cancel()
        await asyncio.gather(*pending, return_exceptions=True)

    # -- events ------------------------------------------------------------------------------

    def _changed(self, change: Change) -> None:
        if change.kind == "link" and change.value in (LinkState.LOST, LinkState.CONNECTED):
            if change.value is LinkState.LOST:
                self.lost_at.setdefault(change.connection, time.monotonic())
            else:
                self.lost_at.pop(change.connection, None)
            self._topology_changed()
        for loop in self._loops:
            loop.wake()

    def waiting(self, grace: float) -> dict[Connection, float]:
        """The lost connections lost less than ``grace`` s ago, with the seconds left."""
        now = time.monotonic()
        return {c: grace - (now - t) for c, t in self.lost_at.items() if now - t < grace}

    def gone(self) -> list[Connection]:
        """The connections lost now (however long ago)."""
        return [c for c in self.lost_at if not c.connected]

    def device_names(self, conn: Connection) -> str:
        """The devices a connection serves, as a person reads them (``Axis``, ``A, B``)."""
        return ", ".join(sorted(d.name for d in self.devices.values() if d.connection is conn)) or conn.name

    def running_nodes(self) -> list[Node]:
        """Every node of every tree the module runs now."""
        return [n for loop in self._loops for n in loop.tree.iterate()]

    def wake(self) -> None:
        """Wake every running tree."""
        for loop in self._loops:
            loop.wake()

    # -- building trees ----------------------------------------------------------------------

    def skill(self, name: str, node_name: str | None = None, **params: Any) -> RemoteSkill:
        """A RemoteSkill leaf for ``Device.Skill`` with parameters (literals or ``"{key}"``)."""
        return self.leaf_class(name)(name=node_name, remap=params)

    def leaf_class(self, name: str) -> type[RemoteSkill]:
        """The RemoteSkill class of ``Device.Skill``: one port per parameter and result."""
        cls = self._leaf_classes.get(name)
        if cls is None:
            try:
                handle = self.skills[name]
            except KeyError:
                raise KeyError(f"no skill {name!r}; known: {', '.join(sorted(self.skills))}") from None
            cls = self._leaf_classes[name] = remote_skill_class(handle, self.monitor.skills[name],
                                                                self.monitor.alarms)
        return cls

    def condition(self, source: str, name: str | None = None) -> RemoteCondition:
        """A RemoteCondition: ``Device.Condition`` or an expression over remote variables."""
        if source in self.conditions:
            return RemoteCondition(self.conditions[source], self, name=name)
        return RemoteCondition(source, self, name=name)

    def resolve(self, name: str) -> tuple[Connection, ua.NodeId]:
        """``Device.Var`` (state or condition) or ``Device.Skill.Name`` (parameter/result) -> node."""
        parts = name.split(".")
        dev = self.devices.get(parts[0])
        if dev is None or len(parts) < 2:
            raise KeyError(f"{name!r} names no device variable (devices: {', '.join(sorted(self.devices))})")
        nodes = dev.nodes
        if len(parts) == 2:
            nid = nodes.state.get(parts[1]) or nodes.conditions.get(parts[1])
            if nid is not None:
                return dev.connection, nid
        elif len(parts) == 3 and parts[1] in nodes.skills:
            s = nodes.skills[parts[1]]
            nid = s.parameters.get(parts[2]) or s.results.get(parts[2])
            if nid is None and parts[2] == "StateCur":
                nid = s.state_cur
            if nid is not None:
                return dev.connection, nid
        raise KeyError(f"{name!r}: {parts[0]} has no such state variable, condition, parameter or result")

    def registry(self) -> NodeRegistry:
        """A BehaviorTree.CPP XML NodeRegistry with every skill and condition of the module."""
        return module_registry(self)

    # -- running -----------------------------------------------------------------------------

    async def run(self, tree: Node, *, blackboard: Blackboard | Mapping[str, Any] | None = None,
                  timeout: float | None = None, period: float = 0.1, trace: bool = True,
                  groot2: int | None = None, btlog: str | os.PathLike[str] | None = None,
                  on_groot2: Callable[[int], None] | None = None, grace: float = 0.0,
                  adopt: bool = False) -> RunResult:
        """Tick ``tree`` until it finishes; returns status, failure reason, trace and timing.

        ``groot2``: serve the live tree to Groot2 (BehaviorTree.CPP's publisher protocol) on that
        port and the next (0: ports the OS picks; ``on_groot2(port)`` is told which).
        ``btlog``: also record the run as a BehaviorTree.CPP ``.btlog`` file for Groot2's replay.
        ``grace`` > 0: a device that drops out is waited for that long before the task fails;
        ``adopt``: skills left running that no leaf follows are halted and reset
        (:class:`~opcua_skills.client.ridethrough.RideThrough`).
        Cancelling the call halts the tree (waiting for remote halts) before it re-raises.
        """
        bb = blackboard if isinstance(blackboard, Blackboard) or blackboard is None else Blackboard(blackboard)
        async with contextlib.AsyncExitStack() as stack:
            if grace > 0 or adopt:
                from .ridethrough import RideThrough

                own, tree = tree, RideThrough(self, tree, grace, adopt)
                stack.callback(tree.remove_child, own)  # the tree can run again (a restart)
            watchers: list[Callable[[Node], None]] = []
            if groot2 is not None:
                publisher = await stack.enter_async_context(
                    Groot2Publisher(tree, port=groot2, registry=module_registry(self)))
                watchers.append(publisher)
                if on_groot2 is not None:
                    on_groot2(publisher.port)
            if btlog is not None:
                recorder = BtLogWriter(tree, btlog, registry=module_registry(self))
                stack.callback(recorder.close)
                watchers.append(recorder)
            loop = TickLoop(tree, blackboard=bb, period=period, timeout=timeout, trace=trace,
                            on_tick=(lambda t, _s: [w(t) for w in watchers]) if watchers else None)
            self._loops.add(loop)
            try:
                return await loop.run()
            finally:
                self._loops.discard(loop)

    # -- composite skills --------------------------------------------------------------------

    async def publish(self, skills: Sequence[CompositeSkill], *, host: str = "127.0.0.1", port: int = 0,
                      security: SecurityConfig | None = None) -> DeviceServer:
        """Publish composite skills (``CompositeSkill``) as ``Objects/<Module>/Skills/<Task>``
        on this module's own server; returns the started DeviceServer (stopped on close).
        ``security`` (a SecurityConfig): secure mode, by default as the module's connections."""
        server = await publish(self, skills, host=host, port=port, security=security)
        self._published.append(server)
        return server
