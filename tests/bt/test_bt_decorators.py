"""Decorators, each as a per-tick table."""

from __future__ import annotations

import pytest

from opcua_skills.bt import (
    ForceFailure,
    ForceSuccess,
    Inverter,
    KeepRunningUntilFailure,
    ManualClock,
    Repeat,
    Retry,
    RunOnce,
    Sequence,
    Status,
    Timeout,
)
from opcua_skills.bt.testing import ScriptedAction, ScriptedLeaf, SlowHaltAction, status_table


def test_inverter_swaps_success_and_failure_and_keeps_running() -> None:
    c = ScriptedLeaf("RSF", name="c")
    d = Inverter(c)
    assert status_table(d, [c], 3) == ["R R", "F S", "S F"]


def test_force_success_and_force_failure() -> None:
    c1, c2 = ScriptedLeaf("RF"), ScriptedLeaf("RS")
    assert status_table(ForceSuccess(c1), [c1], 2) == ["R R", "S F"]
    assert status_table(ForceFailure(c2), [c2], 2) == ["R R", "F S"]


def test_retry_restarts_a_failing_child_in_the_same_tick_when_it_fails_at_once() -> None:
    c = ScriptedAction("FFS", name="c")
    d = Retry(c, 3)
    assert status_table(d, [c], 1) == ["S S"]
    assert c.starts == 3


def test_retry_gives_up_after_n_attempts_with_the_childs_reason() -> None:
    c = ScriptedAction("F", name="c")
    d = Retry(c, 3)
    assert d.tick() is Status.FAILURE
    assert c.starts == 3
    assert d.failure_reason == "c failed"


def test_retry_restarts_an_asynchronous_child_within_the_same_tick() -> None:
    """BehaviorTree.CPP RetryNode: a child that failed after RUNNING is restarted at once."""
    c = ScriptedAction("RFRS", name="c")
    d = Retry(c, 2)
    assert status_table(d, [c], 3) == ["R R", "R R", "S S"]
    assert c.starts == 2


def test_retry_forever_returns_running_between_attempts() -> None:
    c = ScriptedAction("F", name="c")
    d = Retry(c, -1)
    assert [d.tick() for _ in range(3)] == [Status.RUNNING] * 3
    assert c.starts == 3


def test_repeat_counts_successes_and_stops_on_failure() -> None:
    c = ScriptedAction("S", name="c")
    assert Repeat(c, 3).tick() is Status.SUCCESS
    assert c.starts == 3
    f = ScriptedAction("SF", name="f")
    assert Repeat(f, 5).tick() is Status.FAILURE
    assert f.starts == 2


def test_timeout_halts_the_child_and_fails_on_the_injected_clock() -> None:
    clock = ManualClock()
    c = ScriptedAction("R", name="c")
    d = Timeout(c, 2.0).setup(clock=clock)

    def before(i: int) -> None:
        clock.set(float(i))

    assert status_table(d, [c], 3, before) == ["R R", "R R", "F -"]
    assert c.halts == 1
    assert d.failure_reason == "c timed out after 2 s"
    assert d.tick() is Status.RUNNING  # a new activation measures from its own start


def test_timeout_waits_for_a_slow_halt_before_failing() -> None:
    clock = ManualClock()
    c = SlowHaltAction("c")
    d = Timeout(c, 1.0).setup(clock=clock)
    d.tick()
    clock.advance(1.0)
    assert d.tick() is Status.RUNNING and c.is_halting
    c.confirm()
    assert d.tick() is Status.FAILURE


def test_timeout_passes_through_a_child_that_finishes_in_time() -> None:
    c = ScriptedAction("RS")
    d = Timeout(c, 10.0).setup(clock=ManualClock())
    assert [d.tick(), d.tick()] == [Status.RUNNING, Status.SUCCESS]


def test_run_once_runs_the_child_once_then_returns_its_result() -> None:
    c = ScriptedAction("RF", name="c")
    d = RunOnce(c, then_skip=False)
    assert [d.tick() for _ in range(4)] == [Status.RUNNING, Status.FAILURE, Status.FAILURE, Status.FAILURE]
    assert c.ticks == 2


def test_keep_running_until_failure_restarts_a_succeeding_child() -> None:
    c = ScriptedAction("SSRF", name="c")
    d = KeepRunningUntilFailure(c)
    assert [d.tick() for _ in range(4)] == [Status.RUNNING] * 3 + [Status.FAILURE]
    assert c.starts == 3


def test_halting_a_decorator_halts_its_child() -> None:
    c = ScriptedAction("R", name="c")
    root = Sequence("root", [Inverter(Retry(c, 2))])
    root.tick()
    root.halt()
    assert c.halts == 1 and c.status is Status.IDLE


def test_retry_rejects_zero_attempts() -> None:
    with pytest.raises(ValueError):
        Retry(ScriptedLeaf("S"), 0)
