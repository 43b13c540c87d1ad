"""A device's alarms (OPC UA Part 9, Alarms & Conditions) from the ``alarms`` its file declares.

::

    alarms:
      DriveFault: {when: "ErrorCode == 2", type: OffNormalAlarm, severity: 800, message: Drive fault}

Each alarm is a condition object ``Objects/<Device>/<Name>`` (``<Device>.Alarms.<Name>``) of
``OffNormalAlarmType``, ``TripAlarmType`` or ``AlarmConditionType``, with ``HasCondition`` from
the device, which is its SourceNode and an event notifier below the Server object. It is raised
while ``when`` holds over the device's state and cleared when it no longer does; every change is
one event (the same EventId and Time) reported by the device and by the Server object, and its
condition's variables (ActiveState, AckedState, ConfirmedState, Retain, Severity, Message, ...)
read what the last event said. ``Acknowledge`` and ``Confirm`` (the standard methods, called on
the condition with the EventId to acknowledge) need the Operator role in secure mode and are
journalled with the caller; ``ConditionRefresh`` (any role that may subscribe) re-sends every
retained alarm, between RefreshStart and RefreshEnd events, to the subscription that asks.
Those three handlers are linked once per server for every device it hosts; ``withdraw`` (when
the device stops) takes the device's alarms out of them, so a device stopped on a shared server
is no longer acknowledged, confirmed or refreshed.
"""

from __future__ import annotations

import weakref
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from asyncua import Node, Server, ua

from ..conditions import CompiledExpression
from ..model import AlarmSpec
from ..security.roles import Permission
from ..security.server import current_caller
from .hosted import HostedDevice

__all__ = ["ALARM_TYPES", "DeviceAlarms"]

I = ua.ObjectIds  # noqa: E741
ALARM_TYPES = {"OffNormalAlarm": I.OffNormalAlarmType, "TripAlarm": I.TripAlarmType, "Alarm": I.AlarmConditionType}
S = ua.StatusCodes


def _state(flag: bool, true: str, false: str) -> tuple[ua.LocalizedText, bool]:
    return ua.LocalizedText(true if flag else false), flag


@dataclass
class Alarm:
    """One alarm's condition: its node, its state and the generator of its events."""

    name: str
    spec: AlarmSpec
    expr: CompiledExpression
    node: Node
    gen: Any
    active: bool = False
    acked: bool = True
    confirmed: bool = True
    comment: str = ""
    user: str = ""

    @property
    def retain(self) -> bool:
        return self.active or not self.acked or not self.confirmed

    @property
    def event_id(self) -> bytes | None:
        eid = getattr(self.gen.event, "EventId", None)
        return eid.Value if isinstance(eid, ua.Variant) else eid


class _Registry:
    """What the standard methods of one server act on (they are shared by every device it hosts)."""

    def __init__(self) -> None:
        self.alarms: dict[ua.NodeId, tuple[DeviceAlarms, Alarm]] = {}
        self.devices: list[DeviceAlarms] = []
        self.refresh: tuple[Any, Any] | None = None


_REGISTRIES: weakref.WeakKeyDictionary[Any, _Registry] = weakref.WeakKeyDictionary()  # by InternalServer


class DeviceAlarms:
    """The alarms of one device; ``update`` after its values change."""

    def __init__(self, device: HostedDevice) -> None:
        self.device = device
        self.alarms: dict[str, Alarm] = {}
        self.compiled = device.spec.compiled_alarms()

    @property
    def server(self) -> Server:
        return self.device.server

    async def build(self) -> None:
        spec, server, device = self.device.spec, self.server, self.device
        if not spec.alarms:
            return
        root = server.get_node(device.nodes.root)
        await server.nodes.server.add_reference(root.nodeid, I.HasNotifier)
        registry = await self._registry()
        for name, aspec in spec.alarms.items():
            nid = ua.NodeId(f"{device.name}.Alarms.{name}", device.idx)
            node = await root.add_object(nid, ua.QualifiedName(name, device.idx),
                                         objecttype=ua.NodeId(ALARM_TYPES[aspec.type]), instantiate_optional=False)
            await root.add_reference(nid, I.HasCondition, bidirectional=False)
            gen = await server.get_event_generator(ua.NodeId(ALARM_TYPES[aspec.type]), emitting_node=root)
            alarm = self.alarms[name] = Alarm(name, aspec, self.compiled[name], node, gen)
            registry.alarms[nid] = (self, alarm)
            await self._publish(alarm, trigger=False)
        registry.devices.append(self)

    async def _registry(self) -> _Registry:
        key = self.server.iserver
        registry = _REGISTRIES.get(key)
        if registry is None:
            registry = _REGISTRIES[key] = _Registry()
            server = self.server
            server.link_method(server.get_node(ua.NodeId(I.AcknowledgeableConditionType_Acknowledge)),
                               _method(registry, "Acknowledge"))
            server.link_method(server.get_node(ua.NodeId(I.AcknowledgeableConditionType_Confirm)),
                               _method(registry, "Confirm"))
            server.link_method(server.get_node(ua.NodeId(I.ConditionType_ConditionRefresh)), _refresh(registry))
            authorizer = self.device.host.authorizer
            for method in (I.AcknowledgeableConditionType_Acknowledge, I.AcknowledgeableConditionType_Confirm):
                authorizer.protect_call(ua.NodeId(method), Permission.COMMAND)
            authorizer.protect_call(ua.NodeId(I.ConditionType_ConditionRefresh), Permission.READ)  # who may subscribe
            registry.refresh = (
                await server.get_event_generator(ua.NodeId(I.RefreshStartEventType)),
                await server.get_event_generator(ua.NodeId(I.RefreshEndEventType)))
        return registry

    def withdraw(self) -> None:
        """The device stopped: its alarms leave the server's Acknowledge, Confirm and ConditionRefresh."""
        registry = _REGISTRIES.get(self.server.iserver)
        if registry is None:
            return
        for nid in [nid for nid, (owner, _alarm) in registry.alarms.items() if owner is self]:
            del registry.alarms[nid]
        if self in registry.devices:
            registry.devices.remove(self)

    async def update(self, values: Mapping[str, Any], changed: frozenset[str] | set[str] | None = None) -> None:
        """Raise or clear the alarms whose ``when`` reads a changed value."""
        for alarm in self.alarms.values():
            if changed is not None and alarm.expr.names.isdisjoint(changed):
                continue
            active = alarm.expr.truth(values)
            if active == alarm.active:
                continue
            alarm.active = active
            if active:
                alarm.acked = alarm.confirmed = False
                alarm.comment, alarm.user = "", ""
            self._journal(alarm, "raised" if active else "cleared")
            await self._publish(alarm)

    def _journal(self, alarm: Alarm, action: str, **fields: Any) -> None:
        if self.device.journal is not None:
            self.device.journal.note("alarm", alarm=alarm.name, action=action, **fields)

    async def acknowledge(self, alarm: Alarm, method: str, event_id: Any, comment: ua.LocalizedText | None) -> int:
        if event_id != alarm.event_id:
            return S.BadEventIdUnknown
        if method == "Acknowledge":
            if alarm.acked:
                return S.BadConditionBranchAlreadyAcked
            alarm.acked = True
        else:
            if not alarm.acked:
                return S.BadInvalidState  # Part 9: confirm what was acknowledged
            if alarm.confirmed:
                return S.BadConditionBranchAlreadyConfirmed
            alarm.confirmed = True
        alarm.comment = comment.Text if comment is not None and comment.Text else ""
        alarm.user = current_caller() or "anonymous"
        self._journal(alarm, "acknowledged" if method == "Acknowledge" else "confirmed", user=alarm.user,
                      comment=alarm.comment)
        await self._publish(alarm)
        return S.Good

    async def _publish(self, alarm: Alarm, trigger: bool = True) -> None:
        """Set the event's fields from the alarm's state, fire it (device and Server), and write
        the condition's variables to what it says."""
        now = datetime.now(UTC)
        device, spec = self.device, alarm.spec
        ev = alarm.gen.event
        message = spec.message if alarm.active else f"{spec.message} (cleared)"
        fields: dict[str, tuple[Any, ua.VariantType]] = {
            "NodeId": (alarm.node.nodeid, ua.VariantType.NodeId),
            "SourceNode": (device.nodes.root, ua.VariantType.NodeId),
            "SourceName": (device.name, ua.VariantType.String),
            "Message": (ua.LocalizedText(message), ua.VariantType.LocalizedText),
            "Severity": (spec.severity, ua.VariantType.UInt16),
            "ConditionName": (alarm.name, ua.VariantType.String),
            "ConditionClassId": (ua.NodeId(I.BaseConditionClassType), ua.VariantType.NodeId),
            "ConditionClassName": (ua.LocalizedText("BaseConditionClassType"), ua.VariantType.LocalizedText),
            "BranchId": (ua.NodeId(), ua.VariantType.NodeId),
            "Retain": (alarm.retain, ua.VariantType.Boolean),
            "Quality": (ua.StatusCode(S.Good), ua.VariantType.StatusCode),
            "Quality/SourceTimestamp": (now, ua.VariantType.DateTime),
            "LastSeverity": (spec.severity, ua.VariantType.UInt16),
            "LastSeverity/SourceTimestamp": (now, ua.VariantType.DateTime),
            "Comment": (ua.LocalizedText(alarm.comment), ua.VariantType.LocalizedText),
            "Comment/SourceTimestamp": (now, ua.VariantType.DateTime),
            "ClientUserId": (alarm.user, ua.VariantType.String),
            "InputNode": (ua.NodeId(), ua.VariantType.NodeId),
            "SuppressedOrShelved": (False, ua.VariantType.Boolean),
            "NormalState": (ua.NodeId(), ua.VariantType.NodeId),  # normal is "when" false, no one variable
        }
        if not trigger:  # the condition's variables before its first event
            fields |= {"EventId": (b"", ua.VariantType.ByteString), "Time": (now, ua.VariantType.DateTime),
                       "ReceiveTime": (now, ua.VariantType.DateTime)}
        for field, (flag, true, false) in {"EnabledState": (True, "Enabled", "Disabled"),
                                           "ActiveState": (alarm.active, "Active", "Inactive"),
                                           "AckedState": (alarm.acked, "Acknowledged", "Unacknowledged"),
                                           "ConfirmedState": (alarm.confirmed, "Confirmed", "Unconfirmed")}.items():
            text, value = _state(flag, true, false)
            fields[field] = (text, ua.VariantType.LocalizedText)
            fields[f"{field}/Id"] = (value, ua.VariantType.Boolean)
        for key, (value, vtype) in fields.items():
            ev.add_property(key, value, vtype)
        if trigger:
            await alarm.gen.trigger(time_attr=now)
            await self._report_on_server(alarm, ev)
        await self._write_variables(alarm, ev)

    async def _report_on_server(self, alarm: Alarm, ev: Any, subscription_id: int | None = None) -> None:
        """The Server object reports the device's event (one occurrence, so the same EventId)."""
        source = ev.emitting_node
        ev.emitting_node = self.server.nodes.server.nodeid
        try:
            await alarm.gen.isession.subscription_service.trigger_event(ev, subscription_id=subscription_id)
        finally:
            ev.emitting_node = source

    async def _write_variables(self, alarm: Alarm, ev: Any) -> None:
        for path, node in await _variables(alarm.node):
            value = getattr(ev, path, None)
            if value is None or path not in ev.data_types:
                continue
            vtype = ev.data_types[path]
            if isinstance(value, ua.Variant):
                value = value.Value
            await self.server.write_attribute_value(node.nodeid, ua.DataValue(ua.Variant(value, vtype)))

    async def refresh(self, subscription_id: int) -> None:
        for alarm in self.alarms.values():
            if alarm.retain:
                ev = alarm.gen.event
                await alarm.gen.isession.subscription_service.trigger_event(ev, subscription_id=subscription_id)
                await self._report_on_server(alarm, ev, subscription_id)


async def _variables(node: Node, prefix: str = "") -> list[tuple[str, Node]]:
    """The condition's variables by their event-field names (``ActiveState/Id``)."""
    found = []
    for child in await node.get_children(nodeclassmask=ua.NodeClass.Variable):
        path = f"{prefix}{(await child.read_browse_name()).Name}"
        found.append((path, child))
        found += await _variables(child, f"{path}/")
    return found


def _method(registry: _Registry, method: str) -> Any:
    async def handler(parent: ua.NodeId, *args: ua.Variant) -> ua.StatusCode | ua.CallMethodResult:
        owner = registry.alarms.get(parent)
        if owner is None:
            return ua.StatusCode(S.BadNodeIdUnknown)
        if len(args) != 2:
            code = S.BadTooManyArguments if len(args) > 2 else S.BadArgumentsMissing
            return ua.StatusCode(code)
        event_id, comment = args
        bad = [ua.StatusCode(S.Good if ok else S.BadTypeMismatch) for ok in (
            event_id.VariantType == ua.VariantType.ByteString,
            comment.VariantType in (ua.VariantType.LocalizedText, ua.VariantType.Null))]
        if any(not r.is_good() for r in bad):
            return ua.CallMethodResult(StatusCode=ua.StatusCode(S.BadInvalidArgument), InputArgumentResults=bad)
        alarms, alarm = owner
        return ua.StatusCode(await alarms.acknowledge(alarm, method, event_id.Value, comment.Value))

    return handler


def _refresh(registry: _Registry) -> Any:
    async def handler(parent: ua.NodeId, *args: ua.Variant) -> ua.StatusCode:
        if len(args) != 1 or args[0].VariantType != ua.VariantType.UInt32:
            return ua.StatusCode(S.BadInvalidArgument)
        sid = int(args[0].Value)
        assert registry.refresh is not None
        start, end = registry.refresh
        await start.trigger(subscription_id=sid)
        for device in registry.devices:
            await device.refresh(sid)
        await end.trigger(subscription_id=sid)
        return ua.StatusCode(S.Good)

    return handler
