"""Runner (event wake-ups + period), AsyncAction (cancellation confirmed), traces, rendering."""

from __future__ import annotations

import asyncio
import json
from pathlib import Path

import pytest

from opcua_skills.bt import (
    AsyncAction,
    Blackboard,
    BTError,
    ExpressionCondition,
    ManualClock,
    ReactiveSequence,
    Sequence,
    Status,
    skill_bt,
)
from opcua_skills.bt.render import render_dot, render_text, snapshot
from opcua_skills.bt.runner import Runner
from opcua_skills.bt.testing import ScriptedAction, ScriptedCondition, SlowHaltAction, TickCounter
from opcua_skills.bt.trace import TraceRecorder, replay

# -- AsyncAction ------------------------------------------------------------------------------


async def test_async_action_runs_its_coroutine_and_succeeds() -> None:
    async def work() -> None:
        await asyncio.sleep(0)

    a = AsyncAction(work)
    assert a.name == "work"
    assert a.tick() is Status.RUNNING
    await asyncio.sleep(0.01)
    assert a.tick() is Status.SUCCESS


@pytest.mark.parametrize(
    ("result", "status", "reason"),
    [
        (True, Status.SUCCESS, ""),
        (False, Status.FAILURE, "job failed"),
        (Status.FAILURE, Status.FAILURE, "job failed"),
    ],
)
async def test_async_action_maps_results(result: object, status: Status, reason: str) -> None:
    async def job() -> object:
        return result

    a = AsyncAction(job)  # type: ignore[arg-type]
    a.tick()
    await asyncio.sleep(0.01)
    assert a.tick() is status
    assert a.failure_reason == reason


async def test_async_action_exception_is_failure_with_the_exception_as_reason() -> None:
    async def job() -> None:
        raise RuntimeError("following error 3 mm")

    a = AsyncAction(job)
    a.tick()
    await asyncio.sleep(0.01)
    assert a.tick() is Status.FAILURE
    assert a.failure_reason == "following error 3 mm"


async def test_async_action_halt_cancels_and_stays_halting_until_the_task_finished() -> None:
    cleanup_done = asyncio.Event()
    release = asyncio.Event()

    async def move() -> None:
        try:
            await asyncio.sleep(10)
        except asyncio.CancelledError:
            await release.wait()  # stopping takes time
            cleanup_done.set()
            raise

    a = AsyncAction(move)
    a.tick()
    await asyncio.sleep(0)
    a.halt()
    assert a.is_halting and a.status is Status.RUNNING
    await asyncio.sleep(0.01)
    assert a.is_halting  # cancellation requested, not yet confirmed
    release.set()
    await asyncio.sleep(0.01)
    assert cleanup_done.is_set()
    assert not a.is_halting and a.status is Status.IDLE
    assert a.last_halt_timed_out is False


async def test_async_action_halt_that_never_finishes_is_bounded_by_halt_timeout() -> None:
    clock = ManualClock()
    hold = True

    async def stubborn() -> None:
        while True:
            try:
                await asyncio.sleep(10)
            except asyncio.CancelledError:
                if not hold:
                    raise

    a = AsyncAction(stubborn, halt_timeout=1.0).setup(clock=clock)
    a.tick()
    await asyncio.sleep(0)
    a.halt()
    await asyncio.sleep(0.01)
    assert a.tick() is Status.RUNNING and a.is_halting
    clock.advance(1.0)
    assert a.poll_halt() is True
    assert a.last_halt_timed_out is True and a.status is Status.IDLE
    task = next(t for t in asyncio.all_tasks() if t.get_name() == "bt:stubborn")
    hold = False
    task.cancel()  # clean up
    await asyncio.sleep(0.01)
    assert task.done()


def test_async_action_outside_a_loop_is_an_error_naming_it() -> None:
    async def job() -> None:
        return None

    with pytest.raises(BTError, match="job: an AsyncAction must be ticked inside a running asyncio loop"):
        AsyncAction(job).tick()


# -- Runner -----------------------------------------------------------------------------------


async def test_runner_wakes_when_an_async_action_finishes_not_only_at_the_period() -> None:
    async def job() -> None:
        await asyncio.sleep(0.01)

    runner = Runner(Sequence("root", [AsyncAction(job)]), period=5.0)
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    assert await runner.run_until_done(timeout=2.0) is Status.SUCCESS
    assert loop.time() - t0 < 1.0
    assert runner.ticks == 2


async def test_runner_wakes_on_a_blackboard_change() -> None:
    bb = Blackboard({"ready": False})
    tree = Sequence("root", [ExpressionCondition("ready", name="Ready")])
    from opcua_skills.bt import Inverter, KeepRunningUntilFailure

    root = KeepRunningUntilFailure(Inverter(tree))  # RUNNING until ready becomes true
    runner = Runner(root, period=5.0, blackboard=bb)
    loop = asyncio.get_running_loop()
    loop.call_later(0.02, bb.set, "ready", True)
    t0 = loop.time()
    assert await runner.run_until_done(timeout=2.0) is Status.FAILURE
    assert loop.time() - t0 < 1.0


async def test_runner_ticks_at_least_every_period() -> None:
    runner = Runner(TickCounter(3), period=0.01)
    assert await runner.run_until_done(timeout=2.0) is Status.SUCCESS
    assert runner.ticks == 4


async def test_runner_timeout_halts_the_tree_and_raises() -> None:
    act = ScriptedAction("R", name="act")
    runner = Runner(Sequence("root", [act]), period=0.01)
    with pytest.raises(TimeoutError):
        await runner.run_until_done(timeout=0.05)
    assert act.halts == 1 and act.status is Status.IDLE


async def test_runner_stop_halts_and_waits_for_a_slow_halt() -> None:
    slow = SlowHaltAction("slow")
    runner = Runner(Sequence("root", [slow]), period=0.01)
    loop = asyncio.get_running_loop()
    loop.call_later(0.03, runner.stop)
    loop.call_later(0.06, slow.confirm)
    assert await runner.run_until_done(timeout=2.0) is Status.IDLE
    assert slow.status is Status.IDLE and slow.halts == 1


async def test_runner_visitors_see_every_tick() -> None:
    seen: list[Status] = []
    runner = Runner(TickCounter(2), period=0.001)
    runner.add_visitor(lambda tree: seen.append(tree.status))
    await runner.run_until_done(timeout=2.0)
    assert seen == [Status.RUNNING, Status.RUNNING, Status.SUCCESS]


def test_runner_tick_once_and_request_tick_wake() -> None:
    act = ScriptedAction("RS", name="act")
    runner = Runner(Sequence("root", [act]))
    assert runner.tick_once() is Status.RUNNING
    act.request_tick()
    assert runner._woken is True
    assert runner.tick_once() is Status.SUCCESS


# -- trace and rendering ----------------------------------------------------------------------------


def _skill() -> tuple[Sequence, ScriptedCondition, ScriptedAction]:
    post = ScriptedCondition("FFS", name="AtTarget")
    act = ScriptedAction("R", name="Move")
    tree = skill_bt(
        [ScriptedCondition("S", name="TargetSet")],
        [ScriptedCondition("S", name="NoError")],
        [post],
        act,
        name="MoveAbsolute",
    )
    return tree, post, act  # type: ignore[return-value]


def test_trace_records_status_changes_per_tick_and_replays_as_text(tmp_path: Path) -> None:
    tree, _, _ = _skill()
    path = tmp_path / "trace.jsonl"
    with TraceRecorder(path, tree, clock=ManualClock()) as rec:
        for _ in range(3):
            tree.tick()
            rec(tree)
    lines = [json.loads(x) for x in path.read_text().splitlines()]
    assert (
        lines[0]["trace"] == "bt"
        and "MoveAbsolute/MoveAbsolute.Run/MoveAbsolute.Guarded/Move" in lines[0]["nodes"]
    )
    assert (
        lines[1]["tick"] == 1
        and lines[1]["changes"]["MoveAbsolute/MoveAbsolute.Run/MoveAbsolute.Guarded/Move"] == "RUNNING"
    )
    assert lines[1]["reasons"] == {"MoveAbsolute/AtTarget": "AtTarget is false"}
    assert len(lines) == 3  # tick 2 changed nothing: no line
    assert lines[2]["tick"] == 3
    assert lines[2]["changes"]["MoveAbsolute"] == "SUCCESS"
    assert lines[2]["changes"]["MoveAbsolute/MoveAbsolute.Run/MoveAbsolute.Guarded/Move"] == "IDLE"
    text = replay(path)
    assert "tick 3 at 0.000 s" in text
    assert "[+] MoveAbsolute: RUNNING -> SUCCESS" in text
    assert "[x] MoveAbsolute/AtTarget: IDLE -> FAILURE  (AtTarget is false)" in text


def test_trace_marks_halting_nodes() -> None:
    import io

    inv = ScriptedCondition("SF", name="inv")
    slow = SlowHaltAction("slow")
    tree = ReactiveSequence("rs", [inv, slow])
    buf = io.StringIO()
    rec = TraceRecorder(buf, tree, clock=ManualClock())
    tree.tick()
    rec(tree)
    tree.tick()
    rec(tree)
    last = json.loads(buf.getvalue().splitlines()[-1])
    assert last["changes"]["rs/slow"] == "HALTING"


def test_render_text_shows_the_operator_view() -> None:
    tree, _, _ = _skill()
    tree.tick()
    assert render_text(tree) == (
        "[~] MoveAbsolute (ReactiveFallback)\n"
        "    [✗] AtTarget -- AtTarget is false\n"
        "    [~] MoveAbsolute.Run (SequenceWithMemory)\n"
        "        [✓] TargetSet\n"
        "        [~] MoveAbsolute.Guarded (ReactiveSequence)\n"
        "            [✓] NoError\n"
        "            [~] Move\n"
    )
    assert render_text(tree, ascii=True).splitlines()[1] == "    [x] AtTarget -- AtTarget is false"


def test_render_dot_and_snapshot() -> None:
    tree, _, _ = _skill()
    tree.tick()
    dot = render_dot(tree)
    assert dot.startswith('digraph "BT" {') and dot.rstrip().endswith("}")
    assert dot.count("->") == 6
    assert 'label="AtTarget", shape=ellipse' in dot
    snap = snapshot(tree)
    json.dumps(snap)
    assert snap["status"] == "RUNNING" and snap["type"] == "ReactiveFallback"
    assert snap["children"][0] == {
        "name": "AtTarget",
        "type": "ScriptedCondition",
        "kind": "Condition",
        "status": "FAILURE",
        "halting": False,
        "failure_reason": "AtTarget is false",
    }


def test_a_composite_written_on_the_public_contract_waits_for_a_slow_halt() -> None:
    """docs/bt.md's example composite: finish() keeps it RUNNING until the halt is confirmed."""
    from opcua_skills.bt import Composite, Node
    from opcua_skills.bt.testing import status_table

    class UntilSuccess(Composite):
        def __init__(self, name: str, children: list[Node]) -> None:
            super().__init__(name, children)
            self.current = 0

        def clear(self) -> None:
            self.current = 0

        def update(self) -> Status:
            s = Status.FAILURE
            while self.current < len(self.children):
                s = self.children[self.current].tick()
                if s is Status.RUNNING:
                    return s
                if s is Status.SUCCESS:
                    return self.finish(s)
                self.current += 1
            return self.done(s)

    first = ScriptedCondition("F", name="first")
    slow = SlowHaltAction("slow")
    outer = UntilSuccess("outer", [UntilSuccess("inner", [first, slow]), ScriptedCondition("S", name="last")])
    assert status_table(outer, [slow], 1) == ["R R"]
    outer.halt()
    assert status_table(outer, [slow], 1) == ["H H"]
    slow.confirm()
    assert outer.poll_halt()
    assert outer.status is Status.IDLE and slow.halts == 1
    assert outer.tick() is Status.RUNNING  # restarted from the first child
