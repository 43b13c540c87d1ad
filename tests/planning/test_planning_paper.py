"""The paper's implementation example, backchained over the in-memory world.

Goals [safety.ok, axis.at_target, robot.at_target]; rows are "<root status> | <world events>".
"""

from __future__ import annotations

from opcua_skills.bt import Fallback, SequenceWithMemory, Status
from opcua_skills.bt.render import render_text
from opcua_skills.planning import Planner, SkillDescription, SkillLibrary, SkillLookup
from opcua_skills.planning.testing import SimWorld, paper_library, tick_table

GOALS = ["safety.ok", "axis.at_target", "robot.at_target"]
READY = {
    "safety.ok": True,
    "robot.reachable": True,
    "axis.no_error": True,
    "axis.powered": True,
    "axis.target_set": True,
}


def world(**overrides: bool) -> SimWorld:
    state = dict(READY)
    state.update({k.replace("__", "."): v for k, v in overrides.items()})
    w = SimWorld(state)
    w.behave("HMI.GetAxisPosition", ticks=2, results={"Position": 0.4})
    w.behave("Axis.MoveAbsolute", ticks=2)
    w.behave("Robot.MoveTo", ticks=1)
    return w


def run(w: SimWorld, library: SkillLibrary | None = None) -> tuple[list[str], Planner]:
    planner = Planner(library or SkillLibrary(paper_library()), w, GOALS)
    return tick_table(planner.build(), w, 30, until_done=True), planner


def test_everything_ready_runs_the_axis_then_the_robot() -> None:
    w = world()
    rows, _ = run(w)
    assert rows == [
        "R | start Axis.MoveAbsolute",
        "R |",
        "R | done Axis.MoveAbsolute, start Robot.MoveTo",
        "S | done Robot.MoveTo",
    ]
    assert ("Axis.MoveAbsolute", "Target") not in w.params  # no HMI value: the axis keeps its own


def test_no_target_set_looks_up_the_hmi_and_the_operators_value_reaches_the_axis() -> None:
    w = world(axis__target_set=False)
    rows, planner = run(w)
    assert rows == [
        "R | start HMI.GetAxisPosition",
        "R |",
        "R | done HMI.GetAxisPosition, start Axis.MoveAbsolute",
        "R |",
        "R | done Axis.MoveAbsolute, start Robot.MoveTo",
        "S | done Robot.MoveTo",
    ]
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.4  # via the blackboard key axis_target
    assert planner.root is not None and planner.root.blackboard is not None
    assert planner.root.blackboard["axis_target"] == 0.4


def test_axis_fault_runs_reset_before_the_move() -> None:
    w = world(axis__no_error=False)
    rows, _ = run(w)
    assert rows == [
        "R | start Axis.Reset",
        "R | done Axis.Reset, start Axis.MoveAbsolute",
        "R |",
        "R | done Axis.MoveAbsolute, start Robot.MoveTo",
        "S | done Robot.MoveTo",
    ]
    assert w.starts["Axis.PowerOn"] == 0


def test_axis_unpowered_runs_power_on_before_the_move() -> None:
    w = world(axis__powered=False)
    rows, _ = run(w)
    assert rows == [
        "R | start Axis.PowerOn",
        "R | done Axis.PowerOn, start Axis.MoveAbsolute",
        "R |",
        "R | done Axis.MoveAbsolute, start Robot.MoveTo",
        "S | done Robot.MoveTo",
    ]
    assert w.starts["Axis.Reset"] == 0


def test_fault_during_the_move_halts_it_resets_powers_on_and_moves_again() -> None:
    w = world()
    w.behave("Axis.MoveAbsolute", ticks=3)
    planner = Planner(SkillLibrary(paper_library()), w, GOALS)
    root = planner.build()

    def fault(i: int) -> None:
        if i == 1:  # before tick 2: a drive fault cuts the power
            w.set(**{"axis.no_error": False, "axis.powered": False})

    rows = tick_table(root, w, 12, before=fault, until_done=True)
    assert rows == [
        "R | start Axis.MoveAbsolute",
        "R | halt Axis.MoveAbsolute, start Axis.Reset",  # invariant false: halt before start
        "R | done Axis.Reset, start Axis.PowerOn",
        "R | done Axis.PowerOn, start Axis.MoveAbsolute",
        "R |",
        "R |",
        "R | done Axis.MoveAbsolute, start Robot.MoveTo",
        "S | done Robot.MoveTo",
    ]


def test_two_skills_for_one_predicate_form_a_fallback_in_priority_order() -> None:
    skills = paper_library() + [
        SkillDescription(
            "Station", "DefaultPosition", post=("axis.target_set",), provides={"Position": "axis_target"},
            priority=-1,
        )
    ]
    w = world(axis__target_set=False)
    w.behave("HMI.GetAxisPosition", ticks=1, fails=True, reason="the operator cancelled")
    w.behave("Station.DefaultPosition", ticks=0, results={"Position": 0.25})
    rows, planner = run(w, SkillLibrary(skills))
    assert rows[:3] == [
        "R | start HMI.GetAxisPosition",
        "R | fail HMI.GetAxisPosition, start Station.DefaultPosition, done Station.DefaultPosition, "
        "start Axis.MoveAbsolute",
        "R |",
    ]
    assert rows[-1] == "S | done Robot.MoveTo"
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.25
    assert planner.root is not None
    text = render_text(planner.root, ascii=True)
    hmi = text.index("HMI.GetAxisPosition (ReactiveFallback)")
    station = text.index("Station.DefaultPosition (ReactiveFallback)")
    assert hmi < station  # priority order: the HMI first


def test_safety_goal_first_an_unacknowledged_trip_is_acknowledged_before_anything_moves() -> None:
    w = world(safety__ok=False, safety__estop_released=True)
    rows, _ = run(w)
    assert w.log[:3] == ["start Safety.Acknowledge", "done Safety.Acknowledge", "start Axis.MoveAbsolute"]
    assert rows[-1] == "S | done Robot.MoveTo"


def test_estop_pressed_fails_with_the_reason_and_starts_nothing() -> None:
    w = world(safety__ok=False, safety__estop_released=False)
    rows, _ = run(w)
    assert rows == ["F |"]
    assert w.log == []


def test_hand_written_tree_with_the_lookup_pattern_gets_the_target_from_the_hmi() -> None:
    """The paper's Fig. bt-lookup-decorator: Fallback(TargetSet, SkillLookup(axis.target_set))
    as MoveAbsolute's precondition; the HMI skill is found in the library at tick time."""
    w = world(axis__target_set=False)
    library = SkillLibrary([d for d in paper_library() if d.device != "HMI"])
    move = library["Axis.MoveAbsolute"]
    ensure = Fallback(
        "EnsureAxisParameters", [w.condition("axis.target_set"), SkillLookup("axis.target_set", library, w)]
    )
    tree = SequenceWithMemory("MoveAxis", [ensure, w.skill_leaf(move)])
    tree.setup()
    assert tree.tick() is Status.FAILURE  # the HMI has not appeared yet
    assert ensure.children[1].failure_reason == "no skill achieves axis.target_set"
    library.add(next(d for d in paper_library() if d.device == "HMI"))  # the HMI appears
    rows = tick_table(tree, w, 10, until_done=True)
    assert rows == [
        "R | start HMI.GetAxisPosition",
        "R |",
        "R | done HMI.GetAxisPosition, start Axis.MoveAbsolute",
        "R |",
        "S | done Axis.MoveAbsolute",
    ]
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.4
