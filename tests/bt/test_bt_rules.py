"""DESIGN section 6, one test per rule, each written as a per-tick status table.

Letters: '-' IDLE, 'R' RUNNING, 'H' RUNNING-halting, 'S' SUCCESS, 'F' FAILURE. Each row lists the
root first, then the watched nodes, after that tick.
"""

from __future__ import annotations

import pytest

from opcua_skills.bt import (
    Action,
    BTError,
    Fallback,
    ManualClock,
    Parallel,
    ReactiveFallback,
    ReactiveSequence,
    Sequence,
    SequenceWithMemory,
    Status,
)
from opcua_skills.bt.testing import (
    EventLog,
    ScriptedAction,
    ScriptedCondition,
    ScriptedLeaf,
    SlowHaltAction,
    TickCounter,
    status_table,
)

# -- rule 1: reactive nodes -----------------------------------------------------------------


def test_reactive_sequence_ticks_every_child_from_the_first_every_tick() -> None:
    guard = ScriptedCondition("SSSS", name="guard")
    act = ScriptedAction("RRRS", name="act")
    root = ReactiveSequence("root", [guard, act])
    expected = [
        "R S R",
        "R S R",
        "R S R",
        "S S S",
    ]
    assert status_table(root, [guard, act], 4) == expected
    assert guard.ticks == 4


def test_reactive_sequence_child_failure_halts_the_running_child() -> None:
    guard = ScriptedCondition("SSF", name="guard")
    act = ScriptedAction("R", name="act")
    root = ReactiveSequence("root", [guard, act])
    expected = [
        "R S R",
        "R S R",
        "F F -",
    ]
    assert status_table(root, [guard, act], 3) == expected
    assert act.halts == 1
    assert root.failure_reason == "guard is false"


def test_reactive_sequence_running_child_halts_other_running_children() -> None:
    a = ScriptedLeaf("SRR", name="a")  # not latched: re-run on every tick
    b = ScriptedAction("R", name="b")
    root = ReactiveSequence("root", [a, b])
    expected = [
        "R S R",  # a succeeds, b starts
        "R R -",  # a running again: b is halted
        "R R -",
    ]
    assert status_table(root, [a, b], 3) == expected
    assert b.halts == 1


def test_reactive_fallback_higher_priority_success_halts_running_lower_child() -> None:
    post = ScriptedCondition("FFS", name="post")
    act = ScriptedAction("R", name="act")
    root = ReactiveFallback("root", [post, act])
    expected = [
        "R F R",
        "R F R",
        "S S -",
    ]
    assert status_table(root, [post, act], 3) == expected
    assert act.halts == 1


def test_reactive_fallback_all_failing_fails_with_last_reason() -> None:
    a = ScriptedCondition("F", name="a")
    b = ScriptedCondition("F", name="b")
    root = ReactiveFallback("root", [a, b])
    assert root.tick() is Status.FAILURE
    assert root.failure_reason == "b is false"


# -- rule 2: halt before start ----------------------------------------------------------------


def test_halt_before_start_fallback_waits_for_slow_halt_before_next_child() -> None:
    log = EventLog()
    inv = ScriptedCondition("SSFF", name="inv")
    slow = SlowHaltAction("slow", log=log)
    other = ScriptedAction("R", name="other", log=log)
    guarded = ReactiveSequence("guarded", [inv, slow])
    root = Fallback("root", [guarded, other])

    def before(i: int) -> None:
        if i == 4:
            slow.confirm()

    expected = [
        "R R R -",
        "R R R -",
        "R R H -",  # invariant false: slow is halting, `other` must not start
        "R R H -",
        "R F - R",  # halt confirmed: only now the fallback moves on
    ]
    assert status_table(root, [guarded, slow, other], 5, before) == expected
    assert log == ["start slow", "halt slow", "halted slow", "start other"]


def test_halt_before_start_reactive_fallback_halts_stale_branch_before_higher_priority_start() -> None:
    log = EventLog()
    cond = ScriptedCondition("FS", name="cond")
    high = ScriptedAction("R", name="high", log=log)
    low = ScriptedAction("R", name="low", log=log)
    root = ReactiveFallback("root", [Sequence("high_branch", [cond, high]), low])
    expected = [
        "R - R",
        "R R -",
    ]
    assert status_table(root, [high, low], 2) == expected
    # BehaviorTree.CPP would log "start high" before "halt low": two machines moving at once
    assert log == ["start low", "halt low", "start high"]


def test_halt_before_start_start_waits_while_stale_branch_is_halting() -> None:
    log = EventLog()
    cond = ScriptedCondition("FS", name="cond")
    high = ScriptedAction("R", name="high", log=log)
    low = SlowHaltAction("low", log=log)
    root = ReactiveFallback("root", [Sequence("high_branch", [cond, high]), low])

    def before(i: int) -> None:
        if i == 3:
            low.confirm()

    expected = [
        "R - R",
        "R R H",  # high waits (RUNNING, not started) while low is halting
        "R R H",
        "R R -",  # low confirmed: high starts now
    ]
    assert status_table(root, [high, low], 4, before) == expected
    assert log == ["start low", "halt low", "halted low", "start high"]
    assert high.starts == 1


def test_halt_before_start_a_halt_that_times_out_releases_the_next_child() -> None:
    clock = ManualClock()
    inv = ScriptedCondition("SF", name="inv")
    slow = SlowHaltAction("slow", halt_timeout=1.0)
    other = ScriptedAction("R", name="other")
    root = Fallback("root", [ReactiveSequence("guarded", [inv, slow]), other]).setup(clock=clock)

    def before(i: int) -> None:
        clock.set(0.5 * i)

    expected = [
        "R R -",  # t=0.0
        "R H -",  # t=0.5 invariant false, halt requested
        "R H -",  # t=1.0
        "R - R",  # t=1.5 halt timed out (forced IDLE): the fallback moves on
    ]
    assert status_table(root, [slow, other], 4, before) == expected
    assert slow.last_halt_timed_out is True


# -- rule 3: the halt contract ----------------------------------------------------------------


def test_halt_is_recursive_and_resets_to_idle() -> None:
    a = ScriptedAction("R", name="a")
    inner = Sequence("inner", [a])
    root = Sequence("root", [inner])
    assert root.tick() is Status.RUNNING
    root.halt()
    assert (root.status, inner.status, a.status) == (Status.IDLE,) * 3
    assert a.halts == 1


def test_halt_is_idempotent_and_calls_on_halted_once() -> None:
    a = ScriptedAction("R", name="a")
    root = Sequence("root", [a])
    root.tick()
    root.halt()
    root.halt()
    a.halt()
    assert a.halts == 1


def test_halt_reaches_only_running_nodes() -> None:
    done = ScriptedAction("S", name="done")
    running = ScriptedAction("R", name="running")
    root = Parallel("root", [done, running], success_threshold=-1, failure_threshold=1)
    assert root.tick() is Status.RUNNING
    root.halt()
    assert done.halts == 0
    assert running.halts == 1
    assert done.status is Status.SUCCESS  # not running: untouched


def test_halt_propagates_no_status_upwards() -> None:
    a = ScriptedAction("R", name="a")
    root = Sequence("root", [a])
    root.tick()
    a.halt()
    assert a.status is Status.IDLE
    assert root.status is Status.RUNNING  # the parent learns nothing from a child's halt


def test_after_halt_the_next_tick_calls_on_start_again() -> None:
    a = ScriptedAction("R", name="a")
    root = Sequence("root", [a])
    root.tick()
    root.tick()
    root.halt()
    root.tick()
    assert a.starts == 2


def test_halt_that_takes_time_stays_halting_until_confirmed() -> None:
    slow = SlowHaltAction("slow")
    root = Sequence("root", [slow])
    root.tick()
    root.halt()
    assert slow.is_halting and root.is_halting
    assert slow.status is Status.RUNNING
    assert root.tick() is Status.RUNNING  # ticking a halting tree only polls the halt
    assert slow.starts == 1
    slow.confirm()
    assert slow.status is Status.IDLE and not slow.is_halting
    assert root.poll_halt() is True
    assert root.status is Status.IDLE
    assert slow.halts == 1
    assert slow.last_halt_timed_out is False


def test_halt_that_takes_time_is_confirmed_by_polling_halt_pending() -> None:
    class Stopping(Action):
        def __init__(self) -> None:
            super().__init__("stopping")
            self.moving = True

        def on_start(self) -> Status:
            return Status.RUNNING

        def on_running(self) -> Status:
            return Status.RUNNING

        def on_halted(self) -> bool:
            return False

        def halt_pending(self) -> bool:
            return self.moving

    node = Stopping()
    node.tick()
    node.halt()
    assert node.tick() is Status.RUNNING and node.is_halting
    node.moving = False
    assert node.poll_halt() is True
    assert node.status is Status.IDLE


def test_halt_that_never_confirms_is_forced_idle_after_halt_timeout() -> None:
    clock = ManualClock()
    slow = SlowHaltAction("slow", halt_timeout=2.0)
    root = Sequence("root", [slow]).setup(clock=clock)
    root.tick()
    root.halt()
    clock.advance(1.9)
    assert root.poll_halt() is False
    clock.advance(0.2)
    assert root.poll_halt() is True
    assert slow.status is Status.IDLE
    assert slow.last_halt_timed_out is True
    assert "not confirmed within 2 s" in slow.last_halt_reason


# -- rule 4: SequenceWithMemory -----------------------------------------------------------------


def test_sequence_with_memory_resumes_at_running_child_without_reticking_earlier() -> None:
    pre = ScriptedCondition("SFFF", name="pre")  # turning false while the action runs
    act = ScriptedAction("RRS", name="act")
    root = SequenceWithMemory("root", [pre, act])
    expected = [
        "R S R",
        "R S R",
        "S S S",
    ]
    assert status_table(root, [pre, act], 3) == expected
    assert pre.ticks == 1


@pytest.mark.parametrize("ending", ["success", "failure", "halt"])
def test_sequence_with_memory_forgets_its_index_on_success_failure_and_halt(ending: str) -> None:
    pre = ScriptedCondition("S", name="pre")
    act = ScriptedAction({"success": "RS", "failure": "RF", "halt": "RR"}[ending], name="act")
    root = SequenceWithMemory("root", [pre, act])
    root.tick()
    root.tick() if ending != "halt" else root.halt()
    assert pre.ticks == 1
    root.tick()  # next activation
    assert pre.ticks == 2, "the next activation must check the first child again"


# -- rule 5: plain Sequence / Fallback -------------------------------------------------------------


def test_sequence_keeps_index_while_running_and_resets_when_finished() -> None:
    a = ScriptedLeaf("S", name="a")
    b = ScriptedAction("RSR", name="b")
    root = Sequence("root", [a, b])
    expected = [
        "R S R",
        "S S S",
        "R S R",  # finished: restarts from a, b restarts
    ]
    assert status_table(root, [a, b], 3) == expected
    assert a.ticks == 2
    assert b.starts == 2


def test_fallback_keeps_index_while_running_and_resets_when_finished() -> None:
    a = ScriptedLeaf("F", name="a")
    b = ScriptedAction("RFR", name="b")
    root = Fallback("root", [a, b])
    expected = [
        "R F R",
        "F F F",
        "R F R",
    ]
    assert status_table(root, [a, b], 3) == expected
    assert a.ticks == 2
    assert b.starts == 2


def test_sequence_failure_reason_names_the_failing_child() -> None:
    root = Sequence("root", [ScriptedCondition("S", name="A"), ScriptedCondition("F", name="AtTarget")])
    assert root.tick() is Status.FAILURE
    assert root.failure_reason == "AtTarget is false"


# -- rule 6: Parallel -------------------------------------------------------------------------------


def test_parallel_succeeds_at_success_threshold_and_halts_the_rest() -> None:
    a = ScriptedAction("RS", name="a")
    b = ScriptedAction("RRS", name="b")
    c = ScriptedAction("R", name="c")
    root = Parallel("root", [a, b, c], success_threshold=2, failure_threshold=2)
    expected = [
        "R R R R",
        "R S R R",
        "S S S -",
    ]
    assert status_table(root, [a, b, c], 3) == expected
    assert c.halts == 1


def test_parallel_fails_at_failure_threshold() -> None:
    a = ScriptedAction("F", name="a")
    b = ScriptedAction("RF", name="b")
    c = ScriptedAction("R", name="c")
    root = Parallel("root", [a, b, c], success_threshold=1, failure_threshold=2)
    expected = [
        "R F R R",
        "F F F -",
    ]
    assert status_table(root, [a, b, c], 2) == expected
    assert root.failure_reason == "b failed"


def test_parallel_fails_as_soon_as_success_is_impossible() -> None:
    a = ScriptedAction("RF", name="a")
    b = ScriptedAction("R", name="b")
    c = ScriptedAction("R", name="c")
    root = Parallel("root", [a, b, c], success_threshold=-1, failure_threshold=-1)
    expected = [
        "R R R R",
        "F F - -",  # 1 failure < 3, but 3 successes can no longer happen
    ]
    assert status_table(root, [a, b, c], 2) == expected
    assert "success impossible" in root.failure_reason


def test_parallel_finished_children_are_not_reticked() -> None:
    a = TickCounter(0, name="a")
    b = TickCounter(3, name="b")
    root = Parallel("root", [a, b])
    for _ in range(4):
        root.tick()
    assert a.ticks == 1
    assert root.status is Status.SUCCESS


@pytest.mark.parametrize(
    ("s", "f"),
    [(4, 1), (1, 4), (0, 1), (1, 0), (-4, 1)],
)
def test_parallel_rejects_impossible_thresholds_at_construction(s: int, f: int) -> None:
    with pytest.raises(BTError, match="Parallel p"):
        Parallel(
            "p",
            [ScriptedLeaf("R"), ScriptedLeaf("R"), ScriptedLeaf("R")],
            success_threshold=s,
            failure_threshold=f,
        )


def test_parallel_rejects_impossible_thresholds_at_setup_when_children_added_later() -> None:
    p = Parallel("p", success_threshold=3)
    p.add_child(ScriptedLeaf("R"))
    with pytest.raises(BTError, match="larger than its 1 children"):
        p.setup()


def test_parallel_minus_one_means_all() -> None:
    a, b = ScriptedAction("S", name="a"), ScriptedAction("RS", name="b")
    root = Parallel("root", [a, b], success_threshold=-1)
    assert status_table(root, [a, b], 2) == ["R S R", "S S S"]


# -- no tick returns IDLE -----------------------------------------------------------------------


def test_tick_returning_idle_is_an_error_naming_the_node() -> None:
    class Broken(Action):
        def on_start(self) -> Status:
            return Status.IDLE

    with pytest.raises(BTError, match="MoveAxis .*Broken.* returned <Status.IDLE"):
        Sequence("root", [Broken("MoveAxis")]).tick()


def test_tick_returning_a_non_status_is_an_error_naming_the_node() -> None:
    class Broken(Action):
        def on_start(self) -> Status:
            return None  # type: ignore[return-value]

    with pytest.raises(BTError, match="Oops"):
        Broken("Oops").tick()
