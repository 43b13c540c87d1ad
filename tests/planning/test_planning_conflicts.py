"""Conflicts, depth cap, cycles, and re-planning when the library changes (reconfiguration)."""

from __future__ import annotations

import asyncio

import pytest

from opcua_skills.bt import Status
from opcua_skills.bt.runner import Runner
from opcua_skills.planning import ConflictEvent, Planner, Refinement, SkillDescription, SkillLibrary
from opcua_skills.planning.testing import SimWorld, tick_table


def cell(**b_kw: object) -> tuple[SkillLibrary, SimWorld]:
    library = SkillLibrary([SkillDescription("Cell", "A", post=["a"]), SkillDescription("Cell", "B", post=["b"])])
    w = SimWorld({"a": True, "b": False})
    w.behave("Cell.A", ticks=1)
    w.behave("Cell.B", ticks=2, on_start={"a": False})  # B undoes the higher-priority goal a
    return library, w


# -- conflicts --------------------------------------------------------------------------------
def test_subtree_that_undoes_a_higher_priority_goal_is_moved_before_it_and_the_plan_succeeds() -> None:
    library, w = cell()
    planner = Planner(library, w, ["a", "b"])
    root = planner.build()
    assert tick_table(root, w, 10, until_done=True) == [
        "R | start Cell.B",
        "R | halt Cell.B, start Cell.A",  # first time: could be a disturbance, restore a
        "R | done Cell.A, start Cell.B",
        "R |",  # B undid a again: confirmed, B's subtree moves before a and keeps running
        "R | done Cell.B, start Cell.A",
        "S | done Cell.A",
    ]
    assert [c.name for c in root.goals.children] == ["b", "a"]
    assert planner.stats.conflicts == [
        ConflictEvent("b", "a", "suspected", "Goals"),
        ConflictEvent("b", "a", "moved", "Goals"),
    ]


def test_with_one_confirmation_the_subtree_moves_at_the_first_conflict() -> None:
    library, w = cell()
    planner = Planner(library, w, ["a", "b"], confirmations=1)
    rows = tick_table(planner.build(), w, 10, until_done=True)
    assert rows == ["R | start Cell.B", "R |", "R | done Cell.B, start Cell.A", "S | done Cell.A"]


def test_two_subtrees_that_undo_each_other_fail_with_a_reason_instead_of_livelocking() -> None:
    library, w = cell()
    w.behave("Cell.A", ticks=1, on_start={"b": False})
    w.behave("Cell.B", ticks=1, on_start={"a": False})
    planner = Planner(library, w, ["a", "b"])
    root = planner.build()
    rows = tick_table(root, w, 20, until_done=True)
    assert rows[-1] == "F | halt Cell.A"
    assert len(rows) == 5
    assert root.failure_reason == "conflict: a and b undo each other"
    assert planner.stats.conflicts[-1].action == "mutual"


def test_a_protected_goal_is_never_overtaken() -> None:
    library, w = cell()
    planner = Planner(library, w, ["a", "b"], protected=["a"])
    root = planner.build()
    rows = tick_table(root, w, 8)
    assert rows[1:5] == [
        "R | halt Cell.B, start Cell.A",
        "R | done Cell.A, start Cell.B",
        "R | halt Cell.B, start Cell.A",
        "R | done Cell.A, start Cell.B",
    ]
    assert [c.name for c in root.goals.children] == ["a", "b"]
    assert {e.action for e in planner.stats.conflicts} == {"protected"}


def test_a_single_external_disturbance_does_not_reorder_the_goals() -> None:
    """An emergency stop while the axis moves must not put the move before safety."""
    library = SkillLibrary(
        [
            SkillDescription("Safety", "Acknowledge", pre=["safety.estop_released"], post=["safety.ok"]),
            SkillDescription("Axis", "MoveAbsolute", post=["axis.at_target"]),
        ]
    )
    w = SimWorld({"safety.ok": True, "safety.estop_released": True})
    w.behave("Axis.MoveAbsolute", ticks=3)
    planner = Planner(library, w, ["safety.ok", "axis.at_target"])
    root = planner.build()

    def estop(i: int) -> None:
        if i == 1:
            w.set(**{"safety.ok": False, "safety.estop_released": False})

    rows = tick_table(root, w, 5, before=estop, until_done=True)
    assert rows == ["R | start Axis.MoveAbsolute", "F | halt Axis.MoveAbsolute"]
    assert root.failure_reason == "no skill achieves safety.estop_released"
    assert [c.name for c in root.goals.children] == ["safety.ok", "axis.at_target"]


# -- depth cap and cycles ---------------------------------------------------------------------
def chain(n: int) -> SkillLibrary:
    """S0 achieves p0 and needs p1, S1 achieves p1 and needs p2, ... the last needs nothing."""
    return SkillLibrary(
        SkillDescription("Chain", f"S{i}", pre=[f"p{i + 1}"] if i < n - 1 else [], post=[f"p{i}"])
        for i in range(n)
    )


def test_depth_cap_leaves_the_condition_at_the_cap_failing_with_a_reason() -> None:
    w = SimWorld()
    planner = Planner(chain(5), w, ["p0"], depth_cap=2)
    root = planner.build()
    assert root.tick() is Status.FAILURE
    assert root.failure_reason == "depth cap 2 reached at p2"
    capped = [n for n in root.iterate() if isinstance(n, Refinement) and n.predicate == "p2"]
    assert len(capped) == 1 and len(capped[0].children) == 1  # a plain condition
    assert w.log == []


def test_under_the_cap_the_chain_runs_deepest_first() -> None:
    w = SimWorld()
    for i in range(5):
        w.behave(f"Chain.S{i}", ticks=0)
    planner = Planner(chain(5), w, ["p0"], depth_cap=5)
    assert tick_table(planner.build(), w, 3, until_done=True) == [
        "S | start Chain.S4, done Chain.S4, start Chain.S3, done Chain.S3, start Chain.S2, done Chain.S2, "
        "start Chain.S1, done Chain.S1, start Chain.S0, done Chain.S0",
    ]
    assert planner.stats.expansions == 5


def test_a_cycle_is_not_expanded_again() -> None:
    library = SkillLibrary(
        [SkillDescription("X", "P", pre=["q"], post=["p"]), SkillDescription("X", "Q", pre=["p"], post=["q"])]
    )
    w = SimWorld()
    root = Planner(library, w, ["p"]).build()
    assert root.tick() is Status.FAILURE
    assert root.failure_reason == "cycle: p is already being achieved further up"


def test_no_achiever_fails_with_a_reason() -> None:
    root = Planner(SkillLibrary(), SimWorld(), ["axis.at_target"]).build()
    assert root.tick() is Status.FAILURE
    assert root.failure_reason == "no skill achieves axis.at_target"


def test_planner_checks_its_arguments() -> None:
    with pytest.raises(ValueError):
        Planner(SkillLibrary(), SimWorld(), [])
    with pytest.raises(ValueError):
        Planner(SkillLibrary(), SimWorld(), ["a"], depth_cap=-1)
    with pytest.raises(Exception, match="not a BTFactory"):
        Planner(SkillLibrary(), object(), ["a"])  # type: ignore[arg-type]


# -- re-planning ------------------------------------------------------------------------------
def two_axes() -> SkillLibrary:
    return SkillLibrary(
        [
            SkillDescription("Axis1", "MoveAbsolute", inv=["axis1.powered"], post=["part.at_station"], priority=1),
            SkillDescription("Axis2", "MoveAbsolute", inv=["axis2.powered"], post=["part.at_station"]),
            SkillDescription("Axis2", "PowerOn", post=["axis2.powered"]),
        ]
    )


@pytest.mark.parametrize("halt_ticks", [0, 2])
def test_skill_removed_while_running_replans_and_the_alternative_finishes(halt_ticks: int) -> None:
    library = two_axes()
    w = SimWorld({"axis1.powered": True})
    w.behave("Axis1.MoveAbsolute", ticks=4, halt_ticks=halt_ticks)
    w.behave("Axis2.MoveAbsolute", ticks=2)
    planner = Planner(library, w, ["part.at_station"])

    def disappear(i: int) -> None:
        if i == 2:
            library.remove_device("Axis1")

    rows = tick_table(planner.build(), w, 12, before=disappear, until_done=True)
    if halt_ticks == 0:
        assert rows == [
            "R | start Axis1.MoveAbsolute",
            "R |",
            "R | halt Axis1.MoveAbsolute, start Axis2.PowerOn",  # old tree halted, new one ticked
            "R | done Axis2.PowerOn, start Axis2.MoveAbsolute",
            "R |",
            "S | done Axis2.MoveAbsolute",
        ]
    else:  # the new tree waits until the old skill's halt is confirmed
        assert rows[2:4] == [
            "R | halt Axis1.MoveAbsolute",
            "R | halted Axis1.MoveAbsolute, start Axis2.PowerOn",
        ]
        assert rows[-1] == "S | done Axis2.MoveAbsolute"
    assert planner.stats.replans == 1
    assert planner.stats.replan_reasons == [
        "achievers of part.at_station changed: Axis1.MoveAbsolute, Axis2.MoveAbsolute -> Axis2.MoveAbsolute"
    ]


def test_an_unrelated_library_change_does_not_disturb_the_running_plan() -> None:
    library = two_axes()
    w = SimWorld({"axis1.powered": True})
    w.behave("Axis1.MoveAbsolute", ticks=2)
    planner = Planner(library, w, ["part.at_station"])

    def appear(i: int) -> None:
        if i == 1:
            library.add(SkillDescription("Robot", "MoveTo", post=["robot.at_target"]))

    rows = tick_table(planner.build(), w, 6, before=appear, until_done=True)
    assert rows == ["R | start Axis1.MoveAbsolute", "R |", "S | done Axis1.MoveAbsolute"]
    assert planner.stats.replans == 0


def test_a_device_that_appears_gives_a_failed_goal_its_achiever() -> None:
    library = SkillLibrary()
    w = SimWorld()
    root = Planner(library, w, ["part.at_station"]).build()
    assert root.tick() is Status.FAILURE
    library.add(SkillDescription("Axis2", "MoveAbsolute", post=["part.at_station"]))
    assert tick_table(root, w, 4, until_done=True) == ["R | start Axis2.MoveAbsolute", "S | done Axis2.MoveAbsolute"]


async def test_reconfiguration_first_axis_removed_mid_task_the_second_finishes_it() -> None:
    """With the bt Runner: the library change wakes the runner, which re-plans at once."""
    library = two_axes()
    w = SimWorld({"axis1.powered": True, "axis2.powered": True})
    w.behave("Axis1.MoveAbsolute", ticks=1000)
    w.behave("Axis2.MoveAbsolute", ticks=3)
    planner = Planner(library, w, ["part.at_station"])
    runner = Runner(planner.build(), period=0.002)

    def visitor(_tree: object) -> None:
        if w.starts["Axis1.MoveAbsolute"] and "Axis1.MoveAbsolute" in library and runner.ticks >= 3:
            asyncio.get_running_loop().call_soon(library.remove_device, "Axis1")

    runner.add_visitor(visitor)
    assert await runner.run_until_done(timeout=5) is Status.SUCCESS
    runner.close()
    planner.close()
    assert w.log == ["start Axis1.MoveAbsolute", "halt Axis1.MoveAbsolute", "start Axis2.MoveAbsolute",
                     "done Axis2.MoveAbsolute"]
    assert w.state["part.at_station"] is True
