"""Reactive backchaining, after BehaviorTree.CPP's reactive backchaining example: keep a heater
warm. Goal heater.temp_ok; Heat (invariant heater.powered, 2 ticks) achieves it, PowerOn
(instant) achieves heater.powered; the temperature drifts down and the power fails from
outside. Columns: root, the goal's Refinement, the invariant's Refinement, the Heat leaf, the
PowerOn leaf ('.' = not built yet, '-' idle, R/S/F)."""

from __future__ import annotations

from opcua_skills.bt import Node
from opcua_skills.bt.testing import letter
from opcua_skills.planning import Planner, Refinement, SkillDescription, SkillLibrary
from opcua_skills.planning.testing import SimSkill, SimWorld


def heater() -> tuple[Planner, SimWorld]:
    library = SkillLibrary(
        [
            SkillDescription("Heater", "Heat", inv=["heater.powered"], post=["heater.temp_ok"]),
            SkillDescription("Heater", "PowerOn", post=["heater.powered"]),
        ]
    )
    w = SimWorld({"heater.temp_ok": False, "heater.powered": False})
    w.behave("Heater.Heat", ticks=2)
    w.behave("Heater.PowerOn", ticks=0)
    return Planner(library, w, ["heater.temp_ok"]), w


def find(root: Node, name: str, kind: type) -> Node | None:
    return next((n for n in root.iterate() if n.name == name and isinstance(n, kind)), None)


EXPECTED = [
    # tick  root goal inv Heat PowerOn | world events
    "1  R R S R S | start Heater.PowerOn, done Heater.PowerOn, start Heater.Heat",
    "2  R R S R S |",
    "3  S S S S S | done Heater.Heat",
    "4  S S S S S |",
    "5  S S S S S |",
    "6  R R S R S | start Heater.Heat",  # it cooled down: the expanded goal heats again
    "7  R R S R S |",
    "8  S S S S S | done Heater.Heat",
    "9  S S S S S |",
    "10 R R S R S | start Heater.Heat",  # cooled down again
    "11 R R S R S | halt Heater.Heat, start Heater.PowerOn, done Heater.PowerOn, start Heater.Heat",
    "12 R R S R S |",
    "13 S S S S S | done Heater.Heat",
    "14 S S S S S |",
]


def test_heater_is_kept_warm_tick_by_tick() -> None:
    planner, w = heater()
    root = planner.build()
    rows = []
    for t in range(1, 15):
        if t in (6, 10):
            w["heater.temp_ok"] = False  # drift
        if t == 11:
            w["heater.powered"] = False  # the power fails while heating
        n = len(w.log)
        root.tick()  # ticked on, also after SUCCESS: a controller keeping the goal
        cells = [letter(root)] + [
            letter(x) if x is not None else "."
            for x in (
                find(root, "heater.temp_ok", Refinement),
                find(root, "heater.powered", Refinement),
                find(root, "Heater.Heat", SimSkill),
                find(root, "Heater.PowerOn", SimSkill),
            )
        ]
        rows.append(f"{t:<2} {' '.join(cells)} | {', '.join(w.log[n:])}".rstrip())
    assert rows == EXPECTED
    # how often each condition was ticked: temp_ok twice per tick while false (the goal's
    # condition and Heat's postcondition), once while true; powered only under a running Heat
    assert dict(w.condition_ticks) == {"heater.temp_ok": 24, "heater.powered": 12}
    assert dict(w.starts) == {"Heater.PowerOn": 2, "Heater.Heat": 4}
    assert dict(w.halts) == {"Heater.Heat": 1}
    assert planner.stats.expansions == 2  # each condition expanded once, then reused
    assert planner.stats.replans == 0 and planner.stats.conflicts == []


def test_unexpanded_condition_is_ticked_once_per_tick_and_nothing_is_built() -> None:
    planner, w = heater()
    w.set(**{"heater.temp_ok": True})
    root = planner.build()
    for _ in range(3):
        assert root.tick().value == "SUCCESS"
    assert w.condition_ticks == {"heater.temp_ok": 3}
    goal = root.goals.children[0]
    assert isinstance(goal, Refinement) and not goal.expanded and len(goal.children) == 1


async def test_runner_drives_the_plan_to_success() -> None:
    from opcua_skills.bt.runner import Runner

    planner, w = heater()
    runner = Runner(planner.build(), period=0.001)
    assert (await runner.run_until_done(timeout=5)).value == "SUCCESS"
    assert w.completions == {"Heater.PowerOn": 1, "Heater.Heat": 1}
    runner.close()
