"""Nothing lost (issue 7, item 5): the per-device journal against SIGKILL, restarts and crashes.

The device runs as ``opcua-skills serve --state-dir DIR`` in a subprocess; a plain asyncua
client drives its skills and records every transition event it receives; the process is killed
with SIGKILL (nothing can be flushed on the way out) and the journal is compared with what the
client saw. The file-level tests (truncated line, rotation, switched off) use the Journal and
an in-process server directly.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from asyncua import Client, ua
from fault_rig import DEVICES, EventLog, Served, transitions

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.server import journal as journal_module
from opcua_skills.server.journal import Journal, read_journal
from opcua_skills.statemachine import Command, State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120)]


def d(value: float) -> ua.Variant:
    return ua.Variant(value, ua.VariantType.Double)


class SkillClient:
    """Start/Reset/state of one skill over a plain asyncua client (string NodeIds of DESIGN 4)."""

    def __init__(self, client: Client, device: str, skill: str, idx: int) -> None:
        self.client, self.idx = client, idx
        self.base = f"{device}.Skills.{skill}"
        self.root = client.get_node(ua.NodeId(self.base, idx))

    async def call(self, method: str, *args: ua.Variant) -> None:
        await self.root.call_method(ua.NodeId(f"{self.base}.{method}", self.idx), *args)

    async def state(self) -> State:
        return State(int(await self.client.get_node(ua.NodeId(f"{self.base}.StateCur", self.idx)).read_value()))

    async def wait(self, *states: State, timeout: float = 15.0) -> None:
        async with asyncio.timeout(timeout):
            while await self.state() not in states:
                await asyncio.sleep(0.01)


async def connect(served: Served) -> tuple[Client, int]:
    client = Client(served.endpoint, timeout=5)
    await client.connect()
    return client, await client.get_namespace_index(f"urn:opcua-skills:{served.device}")


async def drop(client: Client) -> None:
    """Disconnect a client whose server may be gone."""
    with contextlib.suppress(Exception):
        await asyncio.wait_for(client.disconnect(), 2)


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "opcua_skills.cli", *args], capture_output=True, text=True,
                          timeout=30)


async def test_journal_holds_every_transition_the_client_saw_after_sigkill_mid_skill(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        client, idx = await connect(served)
        log = EventLog()
        await log.subscribe(client)
        move, fail = SkillClient(client, "Station", "Move", idx), SkillClient(client, "Station", "Fail", idx)
        await move.call("Start", d(5.0), d(0.05))
        await move.wait(State.COMPLETED)
        await move.call("Reset")
        await fail.call("Start")
        await fail.wait(State.STOPPED)
        await move.call("Start", d(7.0), d(30.0))
        await log.wait_for(("Move", "Starting", "Execute"))
        await asyncio.sleep(0.2)  # mid-skill, nothing in flight
        served.kill()
        await served.wait_dead()
        await drop(client)
    finally:
        await served.stop()
    entries = served.journal()
    assert log.events, "the client received no events"
    assert transitions(entries) == log.events  # every transition the client saw, in order, and no other
    assert log.events[-1] == ("Move", "Starting", "Execute")
    starts = [e for e in entries if e.get("to") == "Starting"]
    assert starts[0]["parameters"] == {"Target": 5.0, "Duration": 0.05} and starts[0]["cause"] == "Start"
    assert starts[-1]["parameters"] == {"Target": 7.0, "Duration": 30.0}
    completed = next(e for e in entries if e.get("to") == "Completed")
    assert completed["result"] == "Success" and completed["results"] == {"Reached": 5.0}
    stopped = next(e for e in entries if e.get("to") == "Stopped")
    assert stopped["result"] == "Failure" and stopped["failure_reason"] == "Fail always fails"
    seqs = [e["seq"] for e in entries]
    assert seqs == list(range(1, len(seqs) + 1))
    assert all(e["time"].endswith("Z") and e["device"] == "Station" for e in entries)


async def test_journal_is_ahead_of_the_events_when_killed_at_any_moment(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        client, idx = await connect(served)
        log = EventLog()
        await log.subscribe(client)
        count = SkillClient(client, "Station", "Count", idx)

        async def cycles() -> None:
            while True:
                await count.call("Start", d(0.0))
                await count.wait(State.COMPLETED)
                await count.call("Reset")

        loop = asyncio.create_task(cycles())
        await asyncio.sleep(1.5)
        served.kill()  # wherever the cycle is: between a transition and its event, or not
        await served.wait_dead()
        await asyncio.gather(loop, return_exceptions=True)
        await drop(client)
    finally:
        await served.stop()
    journal = transitions(served.journal())
    assert len(log.events) > 20
    assert journal[:len(log.events)] == log.events  # the journal is never behind what a client saw


async def test_restarted_axis_starts_idle_journals_the_interrupted_move_and_stays_put(tmp_path: Path) -> None:
    served = Served(DEVICES / "axis.yaml", tmp_path)
    await served.start()
    try:
        client, idx = await connect(served)
        power, move = SkillClient(client, "Axis", "PowerOn", idx), SkillClient(client, "Axis", "MoveAbsolute", idx)
        position = client.get_node(ua.NodeId("Axis.State.Position", idx))
        await power.call("Start")
        await power.wait(State.COMPLETED)
        await move.call("Start", d(0.8), d(0.1))
        async with asyncio.timeout(20):
            while float(await position.read_value()) < 0.03:
                await asyncio.sleep(0.02)
        served.kill()
        await served.wait_dead()
        await drop(client)
        await served.start()  # same port, same state directory
        client, idx = await connect(served)
        try:
            move = SkillClient(client, "Axis", "MoveAbsolute", idx)
            assert await move.state() is State.IDLE
            state = {n: client.get_node(ua.NodeId(f"Axis.State.{n}", idx)) for n in ("Position", "Moving", "PoweredOn")}
            first = float(await state["Position"].read_value())
            await asyncio.sleep(1.0)
            assert float(await state["Position"].read_value()) == pytest.approx(first, abs=1e-4)
            assert await state["Moving"].read_value() is False and await state["PoweredOn"].read_value() is False
            assert await move.state() is State.IDLE
        finally:
            await client.disconnect()
    finally:
        await served.stop()
    entries = served.journal()
    restarted = [e for e in entries if e.get("event") == "restarted"]
    assert [(e["skill"], e["state"]) for e in restarted] == [("MoveAbsolute", "Execute")]
    assert restarted[0]["message"] == "restarted: interrupted MoveAbsolute in Execute"
    assert transitions(entries, "PowerOn")[-1] == ("PowerOn", "Completing", "Completed")
    assert [e.get("event") for e in entries].count("started") == 2
    assert [e["seq"] for e in entries] == list(range(1, len(entries) + 1))  # the sequence continued
    shown = cli("journal", str(served.journal_path()), "--tail", "1")
    assert shown.returncode == 0 and "restarted: interrupted MoveAbsolute in Execute" in shown.stdout


async def in_process_journal(path: Path) -> None:
    """A Station in this process journalling to ``path``: one Move that completes, one Fail."""
    async with DeviceServer(load_device(DEVICES / "station.yaml"), journal=path) as dev:
        move, fail = dev.skills["Move"], dev.skills["Fail"]
        assert (await move.command(Command.START, [d(3.0), d(0.0)])).is_good()
        assert (await fail.command(Command.START)).is_good()
        async with asyncio.timeout(10):
            while not (move.state.is_final and fail.state.is_final):
                await asyncio.sleep(0.01)


async def test_journal_command_prints_a_journal_cut_short_by_a_crash_and_warns(tmp_path: Path) -> None:
    path = tmp_path / "journal.jsonl"
    await in_process_journal(path)
    whole = list(read_journal(path))
    with path.open("a") as fh:
        fh.write('{"seq": 99, "time": "2026-')  # the crash came mid-write
    shown = cli("journal", str(path))
    assert shown.returncode == 0, shown.stderr
    lines = shown.stdout.splitlines()
    assert len(lines) == len(whole)
    assert "Station.Move  Idle -> Starting  (Start)  Target=3.0 Duration=0.0" in shown.stdout
    assert "Station.Fail  Stopping -> Stopped  (StateComplete)  result Failure: Fail always fails" in shown.stdout
    assert f"journal.jsonl:{len(whole) + 1}: unreadable line, cut short" in shown.stderr
    as_json = cli("journal", str(path), "--json", "--skill", "Fail", "--tail", "2")
    rows = [json.loads(x) for x in as_json.stdout.splitlines()]
    assert [(r["from"], r["to"]) for r in rows] == [("Execute", "Stopping"), ("Stopping", "Stopped")]
    assert cli("journal", str(tmp_path / "missing.jsonl")).returncode == 2


async def test_reopened_journal_closes_a_cut_line_and_continues_the_sequence(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, "Axis") as j:
        j.transition("Home", "Idle", "Starting", "Start", parameters={})
        j.transition("Home", "Starting", "Execute", "StateComplete")
    with path.open("a") as fh:
        fh.write('{"seq": 4, "ti')
    with Journal(path, "Axis") as j:
        assert j.interrupted == {"Home": "Execute"}
        j.transition("Home", "Idle", "Starting", "Start", parameters={})
    lines = list(read_journal(path))
    assert [ln.entry is None for ln in lines] == [False, False, False, True, False, False, False]
    entries = [ln.entry for ln in lines if ln.entry is not None]
    assert [e["seq"] for e in entries] == [1, 2, 3, 4, 5, 6]
    assert entries[4]["message"] == "restarted: interrupted Home in Execute"
    with Journal(path, "Axis") as j:  # the restart line settled it: Home is no longer interrupted
        assert j.interrupted == {"Home": "Starting"}


async def test_journal_rotates_past_its_cap_and_still_knows_what_was_interrupted(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, "Axis", max_bytes=4000, keep=2) as j:
        j.transition("MoveAbsolute", "Idle", "Starting", "Start", parameters={"Target": 0.5})
        j.transition("MoveAbsolute", "Starting", "Execute", "StateComplete")
        for _ in range(100):
            for a, b in (("Idle", "Starting"), ("Starting", "Execute"), ("Execute", "Completing"),
                         ("Completing", "Completed"), ("Completed", "Resetting"), ("Resetting", "Idle")):
                j.transition("Home", a, b, "StateComplete")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["j.jsonl", "j.jsonl.1", "j.jsonl.2"]
    for p in tmp_path.iterdir():
        assert p.stat().st_size < 4000 + 1000
    first = next(read_journal(path)).entry
    assert first is not None and first["event"] == "rotated" and first["states"]["MoveAbsolute"] == "Execute"
    with Journal(path, "Axis") as j:
        assert j.interrupted == {"MoveAbsolute": "Execute"}


async def test_journal_defaults_to_the_state_directory_and_can_be_switched_off(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPCUA_SKILLS_STATE_DIR", str(tmp_path))
    spec = load_device(DEVICES / "station.yaml")
    async with DeviceServer(spec) as dev:
        assert dev.journal is not None and dev.journal.path == tmp_path / "Station" / "journal.jsonl"
    assert (tmp_path / "Station" / "journal.jsonl").exists()
    (tmp_path / "Station" / "journal.jsonl").unlink()
    for off in (None, False):
        async with DeviceServer(spec, journal=off) as dev:
            assert dev.journal is None
            assert (await dev.skills["Count"].command(Command.START, [d(0.0)])).is_good()
    assert not (tmp_path / "Station" / "journal.jsonl").exists()


SLOW = 0.05  # an fsync this much slower is slow; INLINE_FSYNC_S is set to half of it (a loaded disk stays fast)


def slow_disk(monkeypatch: pytest.MonkeyPatch, seconds: float = SLOW) -> list[bool]:
    """Every fsync takes ``seconds`` longer; returns, per fsync, whether it ran off the loop's thread."""
    monkeypatch.setattr(journal_module, "INLINE_FSYNC_S", SLOW / 2)
    ran_off_loop: list[bool] = []
    loop_thread = threading.get_ident()
    real = os.fsync

    def fsync(fd: int) -> None:
        ran_off_loop.append(threading.get_ident() != loop_thread)
        time.sleep(seconds)
        real(fd)

    monkeypatch.setattr(os, "fsync", fsync)
    return ran_off_loop


async def test_a_lone_commit_fsyncs_on_the_loop_while_the_disk_is_fast(tmp_path: Path,
                                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    with Journal(tmp_path / "j.jsonl", "Cell") as j:
        ran_off_loop = slow_disk(monkeypatch, seconds=0.0)
        for _ in range(3):
            await asyncio.sleep(journal_module.INLINE_QUIET_S * 2)
            j.transition("S", "Completing", "Completed", "StateComplete", sync=False)
            await j.commit()
        assert ran_off_loop == [False, False, False]


async def test_commits_in_a_burst_share_a_threads_fsync_even_on_a_fast_disk(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with Journal(tmp_path / "j.jsonl", "Cell") as j:
        ran_off_loop = slow_disk(monkeypatch, seconds=0.0)
        monkeypatch.setattr(journal_module, "INLINE_QUIET_S", 10.0)  # every commit after the first is "soon"
        j.transition("S0", "Completing", "Completed", "StateComplete", sync=False)
        await j.commit()
        for i in range(1, 11):  # ten skills end at once, right after
            j.transition(f"S{i}", "Completing", "Completed", "StateComplete", sync=False)
        await asyncio.gather(*(j.commit() for _ in range(10)))
        assert ran_off_loop == [False, True]


async def test_group_commit_one_fsync_in_a_thread_covers_every_final_line_written_before_it(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    with Journal(tmp_path / "j.jsonl", "Cell") as j:
        ran_off_loop = slow_disk(monkeypatch)
        j.transition("S0", "Completing", "Completed", "StateComplete", sync=False)
        await j.commit()  # fast so far: on the loop, and found slow
        assert ran_off_loop == [False]
        for i in range(1, 11):  # ten skills end at once
            j.transition(f"S{i}", "Completing", "Completed", "StateComplete", sync=False)
        await asyncio.gather(*(j.commit() for _ in range(10)))
        assert ran_off_loop == [False, True]
        j.transition("S0", "Completed", "Resetting", "Reset", sync=False)
        await j.commit()  # a line written after the last fsync: one more, still slow, so in a thread
        assert ran_off_loop == [False, True, True]
        await j.commit()  # nothing new: none
        assert ran_off_loop == [False, True, True]
        monkeypatch.undo()  # the disk is fast again: the next commit after a fast fsync is inline
        ran_off_loop = slow_disk(monkeypatch, seconds=0.0)
        for _ in range(2):
            await asyncio.sleep(journal_module.INLINE_QUIET_S * 2)  # lone commits, not a burst
            j.transition("S0", "Resetting", "Idle", "StateComplete", sync=False)
            await j.commit()
        assert ran_off_loop == [True, False]
    assert [e.entry["to"] for e in read_journal(tmp_path / "j.jsonl") if e.entry and "to" in e.entry] == \
        ["Completed"] * 11 + ["Resetting", "Idle", "Idle"]


async def test_group_commit_still_rotates_past_the_cap(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, "Axis", max_bytes=2000, keep=1) as j:
        for _ in range(20):
            j.transition("Home", "Completing", "Completed", "StateComplete", sync=False)
            await j.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["j.jsonl", "j.jsonl.1"]
    assert path.stat().st_size < 2000 + 500


async def test_a_final_state_is_published_after_its_fsync_and_the_loop_serves_others_meanwhile(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "j.jsonl"
    async with DeviceServer(load_device(DEVICES / "station.yaml"), journal=path) as dev:
        count = dev.skills["Count"]
        state_cur = count.nodes.state_cur
        gate = threading.Event()
        real = os.fsync
        slow_disk(monkeypatch)  # one cycle on a slow disk: from then on its commits run in a thread
        assert (await count.command(Command.START, [d(0.0)])).is_good()
        async with asyncio.timeout(10):
            while count.state is not State.COMPLETED:
                await asyncio.sleep(0.005)
        assert (await count.command(Command.RESET)).is_good()

        def slow_fsync(fd: int) -> None:  # this fsync ends when the test lets it
            gate.wait(10)
            real(fd)

        monkeypatch.setattr(os, "fsync", slow_fsync)
        assert (await count.command(Command.START, [d(0.0)])).is_good()
        async with asyncio.timeout(10):
            while path.read_text().count('"to": "Completed"') < 2:  # the second run's line
                await asyncio.sleep(0.005)  # the loop runs while the fsync waits in its thread
        await asyncio.sleep(0.05)
        published = dev.server.get_node(state_cur)
        assert await published.read_value() != int(State.COMPLETED)  # written, not yet on the disk
        gate.set()
        async with asyncio.timeout(10):
            while await published.read_value() != int(State.COMPLETED):
                await asyncio.sleep(0.005)
        monkeypatch.setattr(os, "fsync", real)


async def test_lines_encoded_once_keep_each_values_own_json_type(tmp_path: Path) -> None:
    """1, 1.0 and True are equal as Python keys; the lines made from them must not be shared."""
    path = tmp_path / "j.jsonl"
    values = [1, 1.0, True, 1, {"A": 1}, {"A": 1.0}, {"A": True}]
    with Journal(path, "Cell") as j:
        for value in values:
            j.transition("S", "Idle", "Starting", "Start", sync=False,
                         parameters=value if isinstance(value, dict) else {"X": value})
    written = [e.entry["parameters"] for e in read_journal(path) if e.entry and "parameters" in e.entry]
    assert [json.dumps(p) for p in written] == [json.dumps(v if isinstance(v, dict) else {"X": v}) for v in values]
