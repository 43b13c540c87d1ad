"""Skill journals served as event history (OPC UA Part 11, HistoryRead with ReadEventDetails).

Each journalled transition (``server/journal.py``) is a past ``SkillTransitionEventType``:
FromState, ToState, Transition (with their Ids), FromStateCur/ToStateCur, SkillName,
IntermediateResult (the run's Result once it ended), SourceNode/SourceName, Time (when it was
journalled), Severity, and a Message that says who commanded it, with what parameters and what
came of it (``Station.Move  Idle -> Starting  (Start by otto)  Target=12.5``). A HistoryRead on a
skill reads its transitions; on the device or the Server object, every skill's. The journal
outlives the process, so a restarted device serves the runs before its restart too.

Times are inclusive; StartTime after EndTime reads backwards (Part 11 6.4.2); NumValuesPerNode
bounds one answer, and the continuation point resumes after the last event returned. An answer
holds at most ``MAX_EVENTS_PER_READ`` events, fewer when the filter selects many fields (at most
``MAX_FIELDS_PER_READ`` fields in all), whatever NumValuesPerNode says (0 included); the
continuation point gives the rest. The journals are scanned and the events built in one worker
thread of their own, never on the event loop: asyncua's storage interface is called on it, and a
read of one full 8 MiB journal held the loop - every skill and client of the server - for 6.4 s
(measured), a Server object's read on a shared server every journal of it. One storage
per server answers for every device it hosts (a device that stops is withdrawn from it); data
history stays with asyncua's own storage.
``Server/ServerCapabilities/HistoryServerCapabilities/AccessHistoryEventsCapability`` is true,
and the skills', the devices' and the Server object's EventNotifier include HistoryRead.
"""

from __future__ import annotations

import asyncio
import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from asyncua import ua
from asyncua.common.events import Event
from asyncua.server.history import HistoryStorageInterface

from ..statemachine import State
from .hosted import HostedDevice
from .journal import format_line, read_journal
from .typemodel import state_node_id, transition_node_id

__all__ = ["MAX_EVENTS_PER_READ", "MAX_FIELDS_PER_READ", "JournalHistory", "serve_journal_history",
           "withdraw_journal_history"]

MAX_EVENTS_PER_READ = 1000
MAX_FIELDS_PER_READ = 5_000  # events times select clauses: asyncua selects and encodes them on the loop
_READER = ThreadPoolExecutor(max_workers=1, thread_name_prefix="journal-history")  # not the fsyncs' threads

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
        fields = len(getattr(evfilter, "SelectClauses", None) or ()) or 1
        most = min(MAX_EVENTS_PER_READ, max(1, MAX_FIELDS_PER_READ // fields))
        want = nb_values if 0 < nb_values <= most else most
        scans = [_Scan.of(source) for source in sources]
        return await asyncio.get_running_loop().run_in_executor(_READER, _page, scans, _bound(start), _bound(end),
                                                                want)


@dataclass(frozen=True)
class _Scan:
    """What a worker thread needs of a source: its journal file and how to make its events."""

    device: HostedDevice
    path: Path | None
    skill: str | None
    roots: dict[str, ua.NodeId]  # skill -> its node (the events' SourceNode)

    @classmethod
    def of(cls, source: _Source) -> _Scan:
        device = source.device
        path = device.journal.path if device.journal is not None else None
        return cls(device, path, source.skill, {name: skill.nodes.root for name, skill in device.skills.items()})


def _page(scans: list[_Scan], lo: datetime | None, hi: datetime | None,
          want: int) -> tuple[list[Event], datetime | None]:
    """The ``want`` events of the journals first in the reading's direction, and the time of the
    next one (the continuation point), if any; runs in the worker thread."""
    backwards = lo is not None and hi is not None and lo > hi
    if backwards:
        lo, hi = hi, lo
    found = [(time, scan, entry) for scan in scans for time, entry in _entries(scan)
             if (lo is None or time >= lo) and (hi is None or time <= hi)]
    found.sort(key=lambda item: item[0], reverse=backwards)
    events = [_event(scan.device, scan.roots[entry["skill"]], entry, time) for time, scan, entry in found[:want]]
    return events, found[want][0] if len(found) > want else None


def _bound(when: datetime | None) -> datetime | None:
    """A time bound, or None when the client gave none (the null DateTime, 1601-01-01)."""
    if when is None or when.year <= 1601:
        return None
    return when if when.tzinfo is not None else when.replace(tzinfo=UTC)


def _entries(scan: _Scan) -> list[tuple[datetime, dict[str, Any]]]:
    """The journal's transitions of the scanned skills, with their times."""
    if scan.path is None or not scan.path.exists():
        return []
    found = []
    for line in read_journal(scan.path):
        entry = line.entry
        if entry is None or "event" in entry or "skill" not in entry or entry["skill"] not in scan.roots:
            continue
        if str(entry.get("from")) not in _STATES or str(entry.get("to")) not in _STATES:
            continue
        if scan.skill is not None and entry["skill"] != scan.skill:
            continue
        try:
            found.append((datetime.fromisoformat(str(entry.get("time")).replace("Z", "+00:00")), entry))
        except ValueError:
            continue  # a line without a readable time is not an event of the history
    return found


def _event(device: HostedDevice, root: ua.NodeId, entry: dict[str, Any], time: datetime) -> Event:
    types = device.types_idx
    source, target = _STATES[str(entry["from"])], _STATES[str(entry["to"])]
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
