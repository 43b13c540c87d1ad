"""AlarmView: the alarms (OPC UA Part 9 conditions) of a module's devices, from their events.

Every connection has one event monitored item on its server's Server object
(``Connection.watch_events`` with :data:`ALARM_FILTER`, in the connection's one subscription)
selecting the standard condition types, any other subtype of ConditionType (``OfType``) and the
RefreshStart/RefreshEnd events; each creation of
the item (first connection and every reconnect) is followed by ConditionRefresh, so the view
starts with the conditions the server retains. Each condition event replaces what the view
knows of that condition (``ConditionId``); a condition whose event says ``Retain`` false is
gone. A lost connection forgets its conditions until the refresh of the next connection.
Every change is told to ``emit`` as a :class:`~opcua_skills.client.monitor.Change` of kind
``alarm`` (key ``Device.Condition``, value the :class:`Alarm` or None when it is gone).

``active(device)`` lists a device's active alarms, most severe first; ``explain(device, since)``
is what a failure reason says about them ("DriveFault (severity 800): Drive fault on Axis");
``acknowledge`` and ``confirm`` call the condition's standard methods with its last EventId.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from asyncua import ua

from .browse import DeviceHandle
from .connection import Connection, LinkState

__all__ = ["ALARM_FILTER", "Alarm", "AlarmView"]

I = ua.ObjectIds  # noqa: E741

#: the condition types of Part 9 that a server's alarms are instances of; the filter selects them
#: by name and also ``OfType ConditionType``, which takes a server's own subtypes too where the
#: server evaluates OfType as Part 4 says (ours do; asyncua 2.1.0 compares the type for equality)
CONDITION_TYPES = tuple(sorted({getattr(I, n) for n in dir(I) if n.endswith(("AlarmType", "ConditionType"))
                                and isinstance(getattr(I, n), int)}))
_REFRESH = (I.RefreshStartEventType, I.RefreshEndEventType)
FIELDS = ("EventId", "EventType", "SourceNode", "SourceName", "Time", "Message", "Severity", "ConditionName",
          "Retain", "ActiveState/Id", "AckedState/Id", "ConfirmedState/Id", "ClientUserId", "Comment")


def _operand(path: str, attribute: ua.AttributeIds = ua.AttributeIds.Value,
             type_id: int = I.BaseEventType) -> ua.SimpleAttributeOperand:
    op = ua.SimpleAttributeOperand()
    op.TypeDefinitionId = ua.NodeId(type_id)
    op.BrowsePath = [ua.QualifiedName(part, 0) for part in path.split("/")] if path else []
    op.AttributeId = attribute
    return op


def _alarm_filter() -> ua.EventFilter:
    evfilter = ua.EventFilter()
    evfilter.SelectClauses = [_operand(f) for f in FIELDS] + [
        _operand("", ua.AttributeIds.NodeId, I.ConditionType)]  # the ConditionId (Part 9 5.5.2)
    either = ua.ContentFilterElement(FilterOperator=ua.FilterOperator.Or,
                                     FilterOperands=[ua.ElementOperand(Index=1), ua.ElementOperand(Index=2)])
    listed = ua.ContentFilterElement(FilterOperator=ua.FilterOperator.InList, FilterOperands=[_operand("EventType")] + [
        ua.LiteralOperand(Value=ua.Variant(ua.NodeId(t))) for t in (*CONDITION_TYPES, *_REFRESH)])
    of_type = ua.ContentFilterElement(FilterOperator=ua.FilterOperator.OfType,
                                      FilterOperands=[ua.LiteralOperand(Value=ua.Variant(ua.NodeId(I.ConditionType)))])
    evfilter.WhereClause = ua.ContentFilter()
    evfilter.WhereClause.Elements = [either, listed, of_type]
    return evfilter


#: the event filter of the one alarm item per connection (see the module docstring)
ALARM_FILTER = _alarm_filter()


@dataclass
class Alarm:
    """One condition as its last event said."""

    condition: ua.NodeId
    device: str
    name: str
    severity: int
    message: str
    active: bool
    acked: bool
    confirmed: bool
    time: datetime
    event_id: bytes
    #: when it last turned active (the event's Time), kept over its later events
    raised_at: datetime
    user: str = ""
    comment: str = ""
    connection: Connection | None = field(default=None, repr=False, compare=False)

    @property
    def key(self) -> str:
        return f"{self.device}.{self.name}"

    @property
    def what(self) -> str:
        """The message without the server's " (cleared)" suffix."""
        return self.message.removesuffix(" (cleared)")

    def __str__(self) -> str:
        return f"{self.name} (severity {self.severity}): {self.what} on {self.device}"


def _text(value: Any) -> str:
    if isinstance(value, ua.LocalizedText):
        return value.Text or ""
    return "" if value is None else str(value)


class AlarmView:
    """The alarms of every connection added (see the module docstring)."""

    def __init__(self, emit: Callable[[str, Alarm | None, Connection], None]) -> None:
        self.alarms: dict[tuple[Connection, ua.NodeId], Alarm] = {}
        self._emit = emit
        self._sources: dict[Connection, dict[ua.NodeId, str]] = {}
        self._refreshing: dict[Connection, set[ua.NodeId]] = {}
        self._refreshed: dict[Connection, asyncio.Event] = {}
        self._off: list[Callable[[], None]] = []

    def add(self, conn: Connection, devices: Iterable[DeviceHandle]) -> None:
        """Know the devices of ``conn`` (their root NodeIds are the alarms' SourceNodes)."""
        first = conn not in self._sources
        sources = self._sources.setdefault(conn, {})
        for dev in devices:
            sources[dev.nodes.root] = dev.name
        if first:
            self._refreshed[conn] = asyncio.Event()
            self._off.append(conn.on_event(lambda ev: self._event(conn, ev)))
            self._off.append(conn.on_state(self._link))

    async def watch(self, conn: Connection, timeout: float = 2.0) -> bool:
        """Subscribe the alarm item of ``conn`` and wait for the first refresh to end (bounded)."""
        if not await conn.watch_events(ua.NodeId(I.Server), ALARM_FILTER, condition_refresh=True):
            return False
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._refreshed[conn].wait(), timeout)
        return self._refreshed[conn].is_set()

    def close(self) -> None:
        for off in self._off:
            off()
        self._off.clear()

    # -- reading -------------------------------------------------------------------------------

    def active(self, device: str | None = None) -> list[Alarm]:
        """The active alarms (of one device), most severe first, then the latest first."""
        found = [a for a in self.alarms.values() if a.active and (device is None or a.device == device)]
        return sorted(found, key=lambda a: (-a.severity, -a.raised_at.timestamp()))

    def explain(self, device: str, since: datetime | None = None, most: int = 3) -> str:
        """What the active alarms say about a failure on ``device``: its own, else those of other
        devices raised since ``since`` (e.g. an emergency stop during the run); "" if none."""
        found = self.active(device)
        if not found and since is not None:
            found = [a for a in self.active() if a.raised_at >= since]
        return "; ".join(str(a) for a in found[:most])

    def find(self, key: str) -> Alarm | None:
        """The alarm ``Device.Condition``."""
        return next((a for a in self.alarms.values() if a.key == key), None)

    # -- acting --------------------------------------------------------------------------------

    async def acknowledge(self, alarm: Alarm, comment: str = "") -> None:
        """Call the condition's Acknowledge with its last EventId (raises ua.UaStatusCodeError)."""
        await self._call(alarm, I.AcknowledgeableConditionType_Acknowledge, comment)

    async def confirm(self, alarm: Alarm, comment: str = "") -> None:
        """Call the condition's Confirm with its last EventId (raises ua.UaStatusCodeError)."""
        await self._call(alarm, I.AcknowledgeableConditionType_Confirm, comment)

    async def _call(self, alarm: Alarm, method: int, comment: str) -> None:
        assert alarm.connection is not None
        await alarm.connection.call(alarm.condition, ua.NodeId(method),
                                    ua.Variant(alarm.event_id, ua.VariantType.ByteString),
                                    ua.Variant(ua.LocalizedText(comment), ua.VariantType.LocalizedText))

    # -- events --------------------------------------------------------------------------------

    def _event(self, conn: Connection, ev: Any) -> None:
        etype = getattr(ev, "EventType", None)
        if etype == ua.NodeId(I.RefreshStartEventType):
            self._refreshing[conn] = set()
            return
        if etype == ua.NodeId(I.RefreshEndEventType):
            seen = self._refreshing.pop(conn, None)
            if seen is not None:  # conditions not re-sent are no longer retained
                for key in [k for k in self.alarms if k[0] is conn and k[1] not in seen]:
                    self._drop(key)
            self._refreshed[conn].set()
            return
        condition = getattr(ev, "NodeId", None)
        if not isinstance(condition, ua.NodeId) or condition.is_null():
            return
        condition = conn.from_server(condition)
        if conn in self._refreshing:
            self._refreshing[conn].add(condition)
        key = (conn, condition)
        if not getattr(ev, "Retain", True):
            self._drop(key)
            return
        source = getattr(ev, "SourceNode", None)
        device = self._sources.get(conn, {}).get(conn.from_server(source)) if isinstance(source, ua.NodeId) else None
        when = getattr(ev, "Time", None)
        when = when if isinstance(when, datetime) else datetime.now(UTC)
        when = when if when.tzinfo is not None else when.replace(tzinfo=UTC)
        active = bool(getattr(ev, "ActiveState/Id", False))
        old = self.alarms.get(key)
        alarm = Alarm(condition=condition, device=device or _text(getattr(ev, "SourceName", "")) or conn.name,
                      name=_text(getattr(ev, "ConditionName", "")) or condition.to_string(),
                      severity=int(getattr(ev, "Severity", 0) or 0), message=_text(getattr(ev, "Message", "")),
                      active=active, acked=bool(getattr(ev, "AckedState/Id", False)),
                      confirmed=bool(getattr(ev, "ConfirmedState/Id", False)), time=when,
                      event_id=bytes(getattr(ev, "EventId", b"") or b""),
                      raised_at=old.raised_at if old is not None and (old.active or not active) else when,
                      user=_text(getattr(ev, "ClientUserId", "")), comment=_text(getattr(ev, "Comment", "")),
                      connection=conn)
        self.alarms[key] = alarm
        self._emit(alarm.key, alarm, conn)

    def _drop(self, key: tuple[Connection, ua.NodeId]) -> None:
        alarm = self.alarms.pop(key, None)
        if alarm is not None:
            self._emit(alarm.key, None, key[0])

    def _link(self, conn: Connection, state: LinkState) -> None:
        if conn.connected:
            return
        self._refreshed[conn].clear()
        self._refreshing.pop(conn, None)
        for key in [k for k in self.alarms if k[0] is conn]:
            self._drop(key)
