"""DeviceServer: a DeviceSpec and its driver, published as the address space of docs/wire-contract.md.

::

    async with DeviceServer(load_device("devices/station.yaml")) as device:
        print(device.endpoint)          # opc.tcp://127.0.0.1:<free port>/
        await device.serve_forever()

The nodes are built by ``addressspace.py`` (every NodeId a stable string, ``<Device>.<path>``
in ``urn:opcua-skills:<Device>``); this class binds the behaviour to them: one ``SkillRuntime``
per skill (which knows the device only as its ``SkillHost``), method handlers, write guards,
authorization, and the event generators and journal its skills use. State
variables follow the driver; conditions are re-evaluated whenever a value they read changes and
published as Boolean variables (under ``Conditions`` and mirrored under each skill). Several
devices can share one ``ServerHost`` (one port, one namespace each).
"""

from __future__ import annotations

import asyncio
import logging
import os
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from typing import Any

from asyncua import ua
from asyncua.crypto.permission_rules import User

from .. import version
from ..codec import (
    ArgumentsRefused,
    DeviceNodes,
    Refusal,
    check_arguments,
    check_variant,
    variant,
)
from ..contract import SKILL_METHODS, device_uri
from ..drivers.base import DeviceState, Driver, MethodRefused, SkillClock, WallClock, load_driver
from ..model import DeviceSpec, ValueSpec
from ..security.config import SecurityConfig
from ..security.roles import Permission
from ..state import state_dir
from ..statemachine import Command, Transition
from .addressspace import build_address_space
from .alarms import DeviceAlarms
from .eventhistory import serve_journal_history, withdraw_journal_history
from .host import ServerHost
from .journal import Journal
from .machinery import MachineryItemState, present_as_machine
from .skill import SkillRuntime
from .valuewriter import ValueSlot, ValueWriter

__all__ = ["DeviceServer"]

log = logging.getLogger(__name__)


class DeviceServer:
    """Publishes one device. Use as an async context manager, or ``start()``/``stop()``.

    ``journal``: where skill transitions are journalled (``server/journal.py``); True (the
    default) is ``state_dir(<device>)/journal.jsonl``, a path is that file, None or False is none.
    """

    def __init__(
        self,
        spec: DeviceSpec,
        driver: Driver | None = None,
        *,
        host: str = "127.0.0.1",
        port: int = 0,
        clock: SkillClock | None = None,
        shared: ServerHost | None = None,
        security: SecurityConfig | None = None,
        journal: str | os.PathLike[str] | bool | None = True,
    ) -> None:
        self.spec = spec
        self.name = spec.device
        self.state = driver.state if driver is not None else DeviceState(spec)
        self.driver = driver or load_driver(spec.driver)(spec, self.state, clock or WallClock())
        self.clock: SkillClock = self.driver.clock  # simulated drivers bring their own clock
        missing = list(self.driver.missing_functions())
        if missing:
            raise ValueError(f"{spec.device}: " + "; ".join(missing))
        if security is None and spec.secure:
            security = SecurityConfig(secure=True)
        self.host = shared or ServerHost(spec.device, host, port, security)
        self._owns_host = shared is None
        self._writer = ValueWriter(self.host.server)  # our values, each written once per change
        self.conditions = spec.compiled_conditions()
        self.condition_values: dict[str, bool] = {}
        self.halt_timeout = float(spec.options.get("halt_timeout", 5.0))
        self.skills: dict[str, SkillRuntime] = {}
        self.last_refusal = ""
        self.idx = 0
        self.nodes = DeviceNodes(ua.NodeId(spec.device))  # where everything is, once built
        self._value_nodes: dict[str, ua.NodeId] = {}
        self._condition_nodes: dict[str, list[ua.NodeId]] = {}
        self._pending: set[str] = set()
        self._refusals: dict[ua.NodeId, str] = {}
        self._dirty = asyncio.Event()
        self._publisher: asyncio.Task[None] | None = None
        self._unlisten: Any = None
        #: called with (skill, transition) after each transition is journalled and published
        self.transition_listeners: list[Any] = []
        if journal is True:
            journal = state_dir(spec.device) / "journal.jsonl"
        self.journal = Journal(journal, spec.device) if journal else None
        self.alarms = DeviceAlarms(self)
        self.machinery_state: MachineryItemState | None = None
        self.host.devices.append(self)

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def server(self) -> Any:
        return self.host.server

    @property
    def types_idx(self) -> int:
        return self.host.types_idx

    @property
    def endpoint(self) -> str:
        return self.host.endpoint

    async def start(self) -> None:
        """Build the address space, start the driver, and (if it owns one) the server."""
        await self.host.init()
        if self.journal is not None:
            self.journal.open()  # before anything can move: a restart is journalled first
        await self._build()
        self._unlisten = self.state.listen(self._values_changed)
        self._publisher = asyncio.create_task(self._publish_loop(), name=f"{self.name}.publish")
        await self.driver.start()
        await self._publish_all()
        self.host.serve(self)
        if self._owns_host:
            await self.host.start()

    async def stop(self) -> None:
        """Halt running skills, stop the driver and the server; safe to call twice."""
        for skill in self.skills.values():
            await skill.halt()
        for skill in self.skills.values():
            await skill.cancel()
        if self._unlisten is not None:
            self._unlisten()
            self._unlisten = None
        if self._publisher is not None:
            self._publisher.cancel()
            await asyncio.gather(self._publisher, return_exceptions=True)
            self._publisher = None
        await self.driver.stop()
        self.host.withdraw(self)
        self.alarms.withdraw()
        withdraw_journal_history(self)
        if self.machinery_state is not None:
            await self.machinery_state.follow("NotAvailable")
        if self._owns_host:
            await self.host.stop()
        if self.journal is not None:
            self.journal.close()

    async def __aenter__(self) -> DeviceServer:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    async def serve_forever(self) -> None:
        await asyncio.Event().wait()

    # -- address space and behaviour -----------------------------------------------------------

    async def _build(self) -> None:
        """Build the nodes (``addressspace.py``), then bind the behaviour: skills, handlers, guards."""
        server, host, spec = self.server, self.host, self.spec
        self.idx = await server.register_namespace(device_uri(self.name))
        nodes = self.nodes = await build_address_space(server, spec, self.idx, self.types_idx, version.__version__)
        for name, var in spec.state.items():
            nid = self._value_nodes[name] = nodes.state[name]
            if var.writable:
                host.guards[nid] = self._state_write_guard(name, var)
                host.authorizer.protect_write(nid, Permission.CONFIGURE)
        for cname, nid in nodes.conditions.items():
            self._condition_nodes.setdefault(cname, []).append(nid)
        for sname, sspec in spec.skills.items():
            self._bind_skill(SkillRuntime(self, sname, sspec, nodes.skills[sname]))
        for mname, nid in nodes.methods.items():
            server.link_method(server.get_node(nid), self._device_method(mname))
            host.authorizer.protect_call(nid, Permission.COMMAND)
        skill_type = server.get_node(ua.NodeId("SkillTransitionEventType", self.types_idx))
        from_server = await server.get_event_generator(skill_type, emitting_node=server.nodes.server)
        for skill in self.skills.values():
            own = await server.get_event_generator(skill_type, emitting_node=server.get_node(skill.nodes.root))
            skill.event_generators += [own]
            skill.also_reported_by = [from_server.event.emitting_node]
            await server.nodes.server.add_reference(skill.nodes.root, ua.ObjectIds.HasNotifier)
        await server.set_build_info(_PRODUCT_URI, "opcua-skills", "opcua-skills device server", version.__version__, version.__version__,
                                    _build_date())
        for skill in self.skills.values():
            await skill.publish_initial()
        await self.alarms.build()
        self.machinery_state = await present_as_machine(self)
        if self.journal is not None:
            await serve_journal_history(self)

    def _bind_skill(self, skill: SkillRuntime) -> None:
        server, host, nodes = self.server, self.host, skill.nodes
        self.skills[skill.name] = skill
        for pname, nid in nodes.parameters.items():
            self._value_nodes[f"{skill.name}.{pname}"] = nid
            host.guards[nid] = self._parameter_write_guard(skill, pname)
            host.authorizer.protect_write(nid, Permission.WRITE_PARAMETER)
        for group in nodes.conditions.values():
            for cname, nid in group.items():
                self._condition_nodes.setdefault(cname, []).append(nid)
        for method in SKILL_METHODS:
            server.link_method(server.get_node(nodes.methods[method]), self._skill_method(skill, method))
            host.authorizer.protect_call(nodes.methods[method], Permission.COMMAND)
        host.authorizer.protect_call(nodes.methods["Start"], _start_permission)
        host.guards[nodes.command_op] = self._command_op_guard(skill)
        host.authorizer.protect_write(nodes.command_op, Permission.COMMAND)

    # -- handlers ----------------------------------------------------------------------------

    def _skill_method(self, skill: SkillRuntime, method: str) -> Any:
        async def handler(parent: ua.NodeId, *args: ua.Variant) -> ua.StatusCode | ua.CallMethodResult:
            if parent != skill.nodes.root:  # asyncua runs a method for any ObjectId it is given
                return ua.StatusCode(ua.StatusCodes.BadMethodInvalid)
            result = await skill.call(method, list(args))
            if not result.StatusCode.is_good():
                await self._flush()  # LastRefusal is readable when the caller gets the refusal
            return result

        return handler

    def _device_method(self, mname: str) -> Any:
        mspec = self.spec.methods[mname]
        fn = self.driver.method_function(mname)
        owners = (self.nodes.methods_folder, self.nodes.root)  # its folder (its parent) or the device itself

        async def handler(parent: ua.NodeId, *args: ua.Variant) -> ua.StatusCode | ua.CallMethodResult | list[ua.Variant]:
            if parent not in owners:  # asyncua runs a method for any ObjectId it is given
                return ua.StatusCode(ua.StatusCodes.BadMethodInvalid)
            try:
                kwargs = check_arguments(mspec.inputs, args, mname)
                await fn(**kwargs)
            except ArgumentsRefused as refusal:
                await self._refuse_method(refusal)
                return refusal.call_result()
            except MethodRefused as refused:
                status = getattr(ua.StatusCodes, refused.status, ua.StatusCodes.BadInvalidState)
                return await self._refuse_method(Refusal(status, f"{mname}: {refused.reason}"))
            return []

        return handler

    def _state_write_guard(self, name: str, spec: Any) -> Any:
        async def guard(value: ua.Variant, user: User) -> ua.StatusCode:
            try:
                checked = check_variant(spec, value, name)
            except Refusal as refusal:
                return self.refused(refusal)
            self.state.set(name, checked, checked=True)
            await self._flush()
            return ua.StatusCode(ua.StatusCodes.Good)

        return guard

    def _parameter_write_guard(self, skill: SkillRuntime, pname: str) -> Any:
        async def guard(value: ua.Variant, user: User) -> ua.StatusCode:
            try:
                checked = skill.accept_parameter_write(pname, value)
            except Refusal as refusal:
                return self.refused(refusal, skill.nodes.last_refusal)
            self.state.set(f"{skill.name}.{pname}", checked)
            await self._flush()
            return ua.StatusCode(ua.StatusCodes.Good)

        return guard

    def _command_op_guard(self, skill: SkillRuntime) -> Any:
        async def guard(value: ua.Variant, user: User) -> ua.StatusCode:
            if isinstance(value.Value, list) or value.VariantType not in (
                    ua.VariantType.UInt32, ua.VariantType.Int32, ua.VariantType.UInt16, ua.VariantType.Int64,
                    ua.VariantType.UInt64):  # an array reached int() and answered BadInternalError
                return self.refused(Refusal(ua.StatusCodes.BadTypeMismatch,
                                            f"CommandOp takes a UInt32 command code, not {value.VariantType.name}"),
                                    skill.nodes.last_refusal)
            try:
                command = Command(int(value.Value))
            except ValueError:
                return self.refused(Refusal(ua.StatusCodes.BadOutOfRange, f"{value.Value} is not a command code"),
                                    skill.nodes.last_refusal)
            status = await skill.command(command)
            if status.is_good():
                await self.server.write_attribute_value(
                    skill.nodes.command_op, ua.DataValue(ua.Variant(int(command), ua.VariantType.UInt32)))
            return status

        return guard

    # -- values, conditions, results ---------------------------------------------------------

    def _values_changed(self, names: frozenset[str]) -> None:
        self._pending |= names
        self._dirty.set()
        for skill in self.skills.values():
            skill.values_changed(names)

    async def _publish_loop(self) -> None:
        while True:
            await self._dirty.wait()
            self._dirty.clear()
            await self._flush()
            if self.machinery_state is not None:
                await self.machinery_state.follow()

    async def _flush(self) -> None:
        """Publish changed values and the conditions that read them."""
        names, self._pending = self._pending, set()
        if not names and not self._refusals:
            return
        now = datetime.now(UTC)
        writes = []
        for name in names:
            nid = self._value_nodes.get(name)
            if nid is not None:
                spec = self._value_spec(name)
                writes.append((nid, variant(spec, self.state.values[name])))
        writes += self._condition_writes(names)
        await self.write_many(writes, now)
        if names:
            await self.alarms.update(self.state.values, names)
        refusals, self._refusals = self._refusals, {}
        await self.write_many([(n, ua.Variant(r, ua.VariantType.String)) for n, r in refusals.items()], now)

    def _condition_writes(self, names: Iterable[str] | None) -> list[tuple[ua.NodeId, ua.Variant]]:
        changed = set(names) if names is not None else None
        writes = []
        for cname, expr in self.conditions.items():
            if changed is not None and not (expr.names & changed):
                continue
            value = expr.truth(self.state.values)
            if self.condition_values.get(cname) is value:
                continue
            self.condition_values[cname] = value
            writes += [(nid, ua.Variant(value, ua.VariantType.Boolean)) for nid in self._condition_nodes.get(cname, [])]
        return writes

    async def _publish_all(self) -> None:
        self._pending = set(self.state.values)
        await self._flush()
        await self.write_many(self._condition_writes(None), datetime.now(UTC))

    def _value_spec(self, name: str) -> ValueSpec:
        if name in self.spec.state:
            return self.spec.state[name]
        skill, _, param = name.partition(".")
        return self.spec.skills[skill].parameters[param]

    async def write_many(self, writes: list[tuple[ua.NodeId, ua.Variant]], now: datetime) -> None:
        """Write values that changed since the last write (server side, no session)."""
        await self._writer.write(writes, source_timestamp=now)

    def value_slot(self, nid: ua.NodeId, attr: ua.AttributeIds = ua.AttributeIds.Value) -> ValueSlot:
        return self._writer.slot(nid, attr)

    async def write_slots(self, writes: list[tuple[ValueSlot, ua.Variant]], now: datetime | None) -> None:
        await self._writer.write_slots(writes, now)

    async def latch(self, values: Mapping[str, Any]) -> None:
        """Start latched these parameter values: into the state (conditions) and ParameterSet."""
        self.state.update(values)
        await self._flush()

    def refused(self, refusal: Refusal, skill_refusal: ua.NodeId | None = None) -> ua.StatusCode:
        """Record why a call or write was refused, as ``<StatusCode>: <reason>``: the device's
        LastRefusal (and ``last_refusal``), and ``skill_refusal`` (the skill's own LastRefusal) when
        a skill refused it. Returns the refusal's status for the caller."""
        text = self.last_refusal = f"{refusal.status_code.name}: {refusal.reason}"
        assert self.nodes.last_refusal is not None
        self._refusals[self.nodes.last_refusal] = text
        if skill_refusal is not None:
            self._refusals[skill_refusal] = text
        self._dirty.set()
        return refusal.status_code

    async def _refuse_method(self, refusal: Refusal) -> ua.StatusCode:
        """A device method's refusal: LastRefusal is readable when the caller gets the status."""
        status = self.refused(refusal)
        await self._flush()
        return status

    async def transition_done(self, skill: SkillRuntime, transition: Transition) -> None:
        if transition.source.is_active is not transition.target.is_active and self.machinery_state is not None:
            await self.machinery_state.follow()
        for listener in self.transition_listeners:
            listener(skill, transition)


def _start_permission(args: Sequence[ua.Variant]) -> Permission:
    """Start alone is a command; Start with arguments also writes the skill's parameters."""
    return Permission.WRITE_PARAMETER if args else Permission.COMMAND


_PRODUCT_URI = "urn:opcua-skills"


def _build_date() -> datetime:
    """When the installed package was built (its files' time), for BuildInfo."""
    return datetime.fromtimestamp(os.path.getmtime(version.__file__), UTC)


