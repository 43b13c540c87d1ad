"""Skill journals served as event history (OPC UA Part 11, HistoryRead with ReadEventDetails).

Each journalled transition (``server/journal.py``) is a past ``SkillTransitionEventType``:
FromState, ToState, Transition (with their Ids), FromStateCur/ToStateCur, SkillName,
IntermediateResult (the run's Result once it ended), SourceNode/SourceName, Time (when it was
journalled), Severity, and a Message that says who commanded it, with what parameters and what
came of it (``Station.Move  Idle -> Starting  (Start by otto)  Target=12.5``). A HistoryRead on a
skill reads its transitions; on the device or the Server object, every skill's. The journal
outlives the process, so a restarted device serves the runs before its restart too.

Times are inclusive; StartTime after EndTime reads backwards (Part 11 6.4.2); NumValuesPerNode
bounds one answer, and the continuation point resumes after the last event returned. One storage
per server answers for every device it hosts (a device that stops is withdrawn from it); data
history stays with asyncua's own storage.
``Server/ServerCapabilities/HistoryServerCapabilities/AccessHistoryEventsCapability`` is true,
and the skills', the devices' and the Server object's EventNotifier include HistoryRead.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import Any

from asyncua import ua
from asyncua.common.events import Event
from asyncua.server.history import HistoryStorageInterface

from ..statemachine import State
from .hosted import HostedDevice
from .journal import format_line, read_journal
from .typemodel import state_node_id, transition_node_id

__all__ = ["JournalHistory", "serve_journal_history", "withdraw_journal_history"]

_STATES = {state.label: state for state in State}
_NOTIFIER = (1 << ua.EventNotifier.SubscribeToEvents) | (1 << ua.EventNotifier.HistoryRead)  # the enum holds bit numbers


@dataclass
class _Source:
    device: HostedDevice
    skill: str | None  # None: every skill of the device


@dataclass
class JournalHistory(HistoryStorageInterface):
    """Event history from the journals of the devices a server hosts; data history is ``data``'s."""

    data: HistoryStorageInterface
    sources: dict[ua.NodeId, list[_Source]] = field(default_factory=dict)

    async def init(self) -> None:
        await self.data.init()

    async def new_historized_node(self, node_id: ua.NodeId, period: Any, count: int = 0) -> None:
        await self.data.new_historized_node(node_id, period, count)

    async def save_node_value(self, node_id: ua.NodeId, datavalue: ua.DataValue) -> None:
        await self.data.save_node_value(node_id, datavalue)

    async def read_node_history(self, node_id: ua.NodeId, start: datetime | None, end: datetime | None,
                                nb_values: int) -> tuple[list[ua.DataValue], datetime | None]:
        return await self.data.read_node_history(node_id, start, end, nb_values)

    async def new_historized_event(self, source_id: ua.NodeId, evtypes: list[ua.NodeId], period: Any,
                                   count: int = 0) -> None:
        await self.data.new_historized_event(source_id, evtypes, period, count)

    async def save_event(self, event: Event) -> None:
        await self.data.save_event(event)

    async def stop(self) -> None:
        await self.data.stop()

    async def read_event_history(self, source_id: ua.NodeId, start: datetime | None, end: datetime | None,
                                 nb_values: int, evfilter: ua.EventFilter) -> tuple[list[Event], datetime | None]:
        sources = self.sources.get(source_id)
        if not sources:
            return await self.data.read_event_history(source_id, start, end, nb_values, evfilter)
        lo, hi = _bound(start), _bound(end)
        backwards = lo is not None and hi is not None and lo > hi
        if backwards:
            lo, hi = hi, lo
        events = [ev for source in sources for ev in _events(source)
                  if (lo is None or ev.Time >= lo) and (hi is None or ev.Time <= hi)]
        events.sort(key=lambda ev: ev.Time, reverse=backwards)
        if nb_values and len(events) > nb_values:
            return events[:nb_values], events[nb_values].Time
        return events, None


def _bound(when: datetime | None) -> datetime | None:
    """A time bound, or None when the client gave none (the null DateTime, 1601-01-01)."""
    if when is None or when.year <= 1601:
        return None
    return when if when.tzinfo is not None else when.replace(tzinfo=UTC)


def _events(source: _Source) -> list[Event]:
    device = source.device
    if device.journal is None or not device.journal.path.exists():
        return []
    found = []
    for line in read_journal(device.journal.path):
        entry = line.entry
        if entry is None or "event" in entry or "skill" not in entry:
            continue
        skill = device.skills.get(entry["skill"])
        source_state, target = _STATES.get(str(entry.get("from"))), _STATES.get(str(entry.get("to")))
        if skill is None or source_state is None or target is None:
            continue
        if source.skill is not None and entry["skill"] != source.skill:
            continue
        found.append(_event(device, skill.nodes.root, entry, source_state, target))
    return found


def _event(device: HostedDevice, root: ua.NodeId, entry: dict[str, Any], source: State, target: State) -> Event:
    types = device.types_idx
    time = datetime.fromisoformat(str(entry["time"]).replace("Z", "+00:00"))
    ev = Event()
    text = format_line(entry).split(None, 2)[2]  # without its time and sequence number
    fields: dict[str, tuple[Any, ua.VariantType]] = {
        "EventId": (json.dumps([device.name, entry.get("seq")]).encode(), ua.VariantType.ByteString),
        "EventType": (ua.NodeId("SkillTransitionEventType", types), ua.VariantType.NodeId),
        "SourceNode": (root, ua.VariantType.NodeId),
        "SourceName": (f"{device.name}.{entry['skill']}", ua.VariantType.String),
        "Time": (time, ua.VariantType.DateTime),
        "ReceiveTime": (time, ua.VariantType.DateTime),
        "Message": (ua.LocalizedText(text), ua.VariantType.LocalizedText),
        "Severity": (100, ua.VariantType.UInt16),
        "FromState": (ua.LocalizedText(source.label), ua.VariantType.LocalizedText),
        "FromState/Id": (state_node_id(types, source), ua.VariantType.NodeId),
        "ToState": (ua.LocalizedText(target.label), ua.VariantType.LocalizedText),
        "ToState/Id": (state_node_id(types, target), ua.VariantType.NodeId),
        "Transition": (ua.LocalizedText(f"{source.label}To{target.label}"), ua.VariantType.LocalizedText),
        "Transition/Id": (transition_node_id(types, source, target), ua.VariantType.NodeId),
        "FromStateCur": (int(source), ua.VariantType.UInt32),
        "ToStateCur": (int(target), ua.VariantType.UInt32),
        "SkillName": (str(entry["skill"]), ua.VariantType.String),
        "IntermediateResult": (str(entry.get("result", "None")), ua.VariantType.String),
    }
    for name, (value, vtype) in fields.items():
        ev.add_property(name, value, vtype)
    return ev


async def serve_journal_history(device: HostedDevice) -> None:
    """Serve the device's journal through HistoryRead (see the module docstring)."""
    server = device.server
    manager = server.iserver.history_manager
    storage = manager.storage
    if not isinstance(storage, JournalHistory):
        storage = JournalHistory(storage)
        manager.set_storage(storage)
        caps = server.get_node(ua.NodeId(ua.ObjectIds.Server_ServerCapabilities))
        history = await caps.get_child("0:HistoryServerCapabilities")
        for name, value in (("AccessHistoryEventsCapability", True), ("MaxReturnEventValues", 0)):
            vtype = ua.VariantType.Boolean if isinstance(value, bool) else ua.VariantType.UInt32
            await server.write_attribute_value((await history.get_child(f"0:{name}")).nodeid,
                                               ua.DataValue(ua.Variant(value, vtype)))
    notifiers = [(server.nodes.server.nodeid, None), (device.nodes.root, None),
                 *((skill.nodes.root, name) for name, skill in device.skills.items())]
    for nid, skill_name in notifiers:
        storage.sources.setdefault(nid, []).append(_Source(device, skill_name))
        await server.write_attribute_value(nid, ua.DataValue(ua.Variant(_NOTIFIER, ua.VariantType.Byte)),
                                           ua.AttributeIds.EventNotifier)


def withdraw_journal_history(device: HostedDevice) -> None:
    """The device stopped: HistoryRead no longer reads its journal (on a shared server the others' stay)."""
    storage = device.server.iserver.history_manager.storage
    if not isinstance(storage, JournalHistory):
        return
    for nid in list(storage.sources):
        kept = [source for source in storage.sources[nid] if source.device is not device]
        if kept:
            storage.sources[nid] = kept
        else:
            del storage.sources[nid]
