"""Skill journals as event history: a client's HistoryRead of events on a skill, on the device and
on the Server object returns the past transitions with their fields - who commanded them, the
parameters and the result - also after the device restarts."""

from __future__ import annotations

import asyncio
import json
import sys
import threading
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest
from asyncua import Client, Node, ua
from asyncua.common.events import get_filter_from_event_type

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer, free_port
from opcua_skills.server.eventfilter import MAX_SELECT_CLAUSES
from opcua_skills.server.eventhistory import MAX_EVENTS_PER_READ, MAX_FIELDS_PER_READ
from opcua_skills.server.sessions import MAX_NODES_PER_HISTORY_READ_EVENTS

pytestmark = pytest.mark.asyncio(loop_scope="module")

COMPLETED = 131072
NO_TIME = datetime(1601, 1, 1, tzinfo=UTC)  # Part 11: no bound


async def run_move(client: Client, device: DeviceServer, target: float) -> None:
    move = client.get_node(device.nodes.skills["Move"].root)
    state = client.get_node(device.nodes.skills["Move"].state_cur)
    await move.call_method("0:Start", ua.Variant(target, ua.VariantType.Double))
    for _ in range(300):
        if await state.read_value() == COMPLETED:
            break
        await asyncio.sleep(0.01)
    await move.call_method("0:Reset")


async def transition_filter(client: Client) -> ua.EventFilter:
    """asyncua's filter for SkillTransitionEventType: every field of it."""
    t = await client.get_namespace_index("urn:opcua-skills:types")
    return await get_filter_from_event_type([client.get_node(ua.NodeId("SkillTransitionEventType", t))])


def read_events(evfilter: ua.EventFilter, count: int, *nodes: ua.NodeId, point: bytes | None = None
                ) -> ua.HistoryReadParameters:
    """A HistoryRead of events on ``nodes``, no time bounds, ``count`` a node (0: all)."""
    return ua.HistoryReadParameters(
        HistoryReadDetails=ua.ReadEventDetails(NumValuesPerNode=count, Filter=evfilter, StartTime=NO_TIME,
                                               EndTime=NO_TIME),
        NodesToRead=[ua.HistoryReadValueId(NodeId=nid, ContinuationPoint=point) for nid in nodes])


async def history(client: Client, node: Node, t: int, **kw: object) -> list[object]:
    event_type = client.get_node(ua.NodeId("SkillTransitionEventType", t))
    return await node.read_event_history(evtypes=event_type, **kw)  # type: ignore[arg-type]


async def test_past_transitions_are_read_by_history_read_across_a_restart(devices_dir: Path, tmp_path: Path) -> None:
    journal = tmp_path / "journal.jsonl"
    spec = load_device(devices_dir / "station.yaml")
    async with DeviceServer(spec, journal=journal) as first, Client(first.endpoint) as client:
        await run_move(client, first, 12.5)
    async with DeviceServer(spec, journal=journal) as device, Client(device.endpoint) as client:
        t = await client.get_namespace_index("urn:opcua-skills:types")
        caps = await client.nodes.server.get_child(["0:ServerCapabilities", "0:HistoryServerCapabilities",
                                                    "0:AccessHistoryEventsCapability"])
        assert await caps.read_value() is True
        move = client.get_node(device.nodes.skills["Move"].root)
        notifier = await move.read_attribute(ua.AttributeIds.EventNotifier)
        assert notifier.Value.Value == (1 << ua.EventNotifier.SubscribeToEvents) | (1 << ua.EventNotifier.HistoryRead)
        await run_move(client, device, 30.0)
        events = await history(client, move, t)
        pairs = [(e.FromState.Text, e.ToState.Text) for e in events]
        run = [("Idle", "Starting"), ("Starting", "Execute"), ("Execute", "Completing"), ("Completing", "Completed"),
               ("Completed", "Resetting"), ("Resetting", "Idle")]
        assert pairs == run + run  # the run before the restart, then this one
        start = events[0]
        assert start.SourceNode == device.nodes.skills["Move"].root and start.SourceName == "Station.Move"
        assert start.Transition.Text == "IdleToStarting" and (start.FromStateCur, start.ToStateCur) == (16, 8)
        assert "by anonymous" in start.Message.Text and "Target=12.5" in start.Message.Text
        completed = events[3]
        assert completed.IntermediateResult == "Success" and "Reached=12.5" in completed.Message.Text
        assert [e.Time for e in events] == sorted(e.Time for e in events)
        on_server = await history(client, client.nodes.server, t)
        assert len(on_server) == 12 and {e.SkillName for e in on_server} == {"Move"}
        count = client.get_node(device.nodes.skills["Count"].root)
        assert await history(client, count, t) == []


async def test_history_read_bounds_times_and_counts(devices_dir: Path, tmp_path: Path) -> None:
    spec = load_device(devices_dir / "station.yaml")
    async with DeviceServer(spec, journal=tmp_path / "journal.jsonl") as device, Client(device.endpoint) as client:
        t = await client.get_namespace_index("urn:opcua-skills:types")
        await run_move(client, device, 5.0)
        middle = datetime.now(UTC)
        await asyncio.sleep(0.01)
        await run_move(client, device, 6.0)
        move = client.get_node(device.nodes.skills["Move"].root)
        later = await history(client, move, t, starttime=middle)
        assert len(later) == 6 and "Target=6.0" in later[0].Message.Text
        earlier = await history(client, move, t, endtime=middle)
        assert len(earlier) == 6 and "Target=5.0" in earlier[0].Message.Text
        backwards = await history(client, move, t, starttime=datetime.now(UTC) + timedelta(seconds=1),
                                  endtime=middle - timedelta(days=1))
        assert [e.Time for e in backwards] == sorted((e.Time for e in backwards), reverse=True)
        everything = await history(client, move, t)
        assert len(everything) == 12
        first = await history(client, move, t, numvalues=4)
        assert [e.EventId for e in first] == [e.EventId for e in everything[:4]]
        evfilter = await transition_filter(client)
        pages, point = [], None
        while True:
            result = (await client.uaclient.history_read(read_events(evfilter, 5, move.nodeid, point=point)))[0]
            pages.append(len(result.HistoryData.Events))
            point = result.ContinuationPoint
            if not point:
                break
        assert pages == [5, 5, 2]


def full_journal(path: Path, megabytes: float) -> int:
    """A journal of Station.Count runs of about ``megabytes``; returns its transitions."""
    steps = [("Idle", "Starting"), ("Starting", "Execute"), ("Execute", "Completing"), ("Completing", "Completed"),
             ("Completed", "Resetting"), ("Resetting", "Idle")]
    lines, size, seq = [], 0, 0
    while size < megabytes * 1024 * 1024:
        for source, target in steps:
            seq += 1
            stamp = (datetime(2026, 1, 1, tzinfo=UTC) + timedelta(milliseconds=seq)).strftime("%Y-%m-%dT%H:%M:%S.%fZ")
            line = json.dumps({"seq": seq, "time": stamp, "device": "Station", "skill": "Count", "from": source,
                               "to": target, "transition": f"{source}To{target}", "cause": "Start"}) + "\n"
            lines.append(line)
            size += len(line)
    path.write_text("".join(lines))
    return seq


def slowest_read_while(endpoint: str, running: threading.Event) -> float:
    """In a thread of its own (its own client and loop, so the reading client's decoding does
    not count): the slowest Read the server answered while ``running`` is set."""

    async def watch() -> float:
        slowest = 0.0
        async with Client(endpoint, timeout=30) as client:
            node = client.get_node(ua.NodeId(ua.ObjectIds.Server_ServerStatus_CurrentTime))
            while running.is_set():
                t0 = time.perf_counter()
                await node.read_value()
                slowest = max(slowest, time.perf_counter() - t0)
                await asyncio.sleep(0.01)
        return slowest

    return asyncio.run(watch())


@pytest.mark.timeout(120)
async def test_a_history_read_of_a_full_journal_is_paged_and_never_holds_the_server(
        devices_dir: Path, tmp_path: Path) -> None:
    """NumValuesPerNode 0 on a full journal built every event on the server's event loop: 6.4 s
    during which it answered no one (8 MiB, measured), and an answer too large to send. The
    server is a ``serve`` process; another client, in a thread of its own, keeps reading."""
    (tmp_path / "Station").mkdir()
    total = full_journal(tmp_path / "Station" / "journal.jsonl", 4)
    port = free_port()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills", "serve", str(devices_dir / "station.yaml"), "--port", str(port),
        "--state-dir", str(tmp_path), stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL)
    endpoint = f"opc.tcp://127.0.0.1:{port}/"
    try:
        assert proc.stdout is not None
        async with asyncio.timeout(60):
            while not (await proc.stdout.readline()).startswith(b"serving"):
                pass
        async with Client(endpoint, timeout=60) as client:
            evfilter = await transition_filter(client)
            running = threading.Event()
            running.set()
            watcher = asyncio.create_task(asyncio.to_thread(slowest_read_while, endpoint, running))
            await asyncio.sleep(1.0)  # the watcher is connected and reading
            try:
                result = (await client.uaclient.history_read(read_events(evfilter, 0, ua.NodeId(ua.ObjectIds.Server))))[0]
            finally:
                running.clear()
                slowest = await watcher
        page = min(MAX_EVENTS_PER_READ, MAX_FIELDS_PER_READ // len(evfilter.SelectClauses))
        assert len(result.HistoryData.Events) == page and result.ContinuationPoint  # the rest by continuation
        assert total > 10 * page
        assert slowest < 1.0, f"a Read waited {slowest:.2f} s while the history was read"
    finally:
        proc.terminate()
        await proc.wait()


async def test_a_history_read_of_events_is_bounded_in_nodes_and_filter(devices_dir: Path, tmp_path: Path) -> None:
    spec = load_device(devices_dir / "station.yaml")
    async with DeviceServer(spec, journal=tmp_path / "journal.jsonl") as device, Client(device.endpoint) as client:
        evfilter = await transition_filter(client)

        async def read(nodes: int, selects: int = 1) -> None:
            fil = ua.EventFilter(SelectClauses=evfilter.SelectClauses[:1] * selects, WhereClause=ua.ContentFilter())
            await client.uaclient.history_read(read_events(fil, 1, *[ua.NodeId(ua.ObjectIds.Server)] * nodes))

        await read(MAX_NODES_PER_HISTORY_READ_EVENTS)
        with pytest.raises(ua.UaStatusCodeError) as too_many:
            await read(MAX_NODES_PER_HISTORY_READ_EVENTS + 1)  # each would scan every journal of the server
        assert too_many.value.code == ua.StatusCodes.BadTooManyOperations
        with pytest.raises(ua.UaStatusCodeError) as too_wide:
            await read(1, selects=MAX_SELECT_CLAUSES + 1)
        assert too_wide.value.code == ua.StatusCodes.BadEventFilterInvalid
