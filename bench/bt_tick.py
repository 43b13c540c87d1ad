#!/usr/bin/env python3
"""Benchmark: microseconds per tick of three trees, ours vs py_trees, side by side in one run.

(a) sequence100: a Sequence of 100 succeeding leaves
(b) parallel100: a Parallel of 100 running leaves
(c) skills10:    10 Skill_BTs (ReactiveFallback(post, SequenceWithMemory(pre,
                 ReactiveSequence(inv, action)))) in a Parallel, the actions running
(d) scripted10:  a Sequence of 10 groups of BehaviorTree.CPP script nodes: Script "x := 1",
                 ScriptCondition "x > 0 && mode == 'auto'" and AlwaysSuccess _skipIf="x < 0";
                 py_trees' nearest: SetBlackboardVariable, CheckBlackboardVariableValues(and)
                 and Selector(CheckBlackboardVariableValue(x < 0), Success)

Prints a table, then as its LAST line one JSON object (README: Benchmarks).
``--quick`` runs a small number of ticks (a smoke test, not a measurement).
"""

from __future__ import annotations

import argparse
import operator
import os
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from report import emit, figure  # noqa: E402  (bench/report.py)

from opcua_skills.bt import (  # noqa: E402
    Action,
    AlwaysRunning,
    AlwaysSuccess,
    Blackboard,
    Condition,
    Node,
    Parallel,
    Script,
    ScriptCondition,
    Sequence,
    Status,
    skill_bt,
)

try:
    import py_trees
except ImportError:  # pragma: no cover - the baseline is optional
    py_trees = None


# -- our trees -------------------------------------------------------------------------------
class _Running(Action):
    def on_start(self) -> Status:
        return Status.RUNNING

    def on_running(self) -> Status:
        return Status.RUNNING


def ours_sequence100() -> Node:
    return Sequence("seq", [AlwaysSuccess(f"s{i}") for i in range(100)])


def ours_parallel100() -> Node:
    return Parallel(
        "par", [AlwaysRunning(f"r{i}") for i in range(100)], success_threshold=-1, failure_threshold=1
    )


def ours_skills10() -> Node:
    def skill(i: int) -> Node:
        return skill_bt(
            [Condition(lambda: True, name=f"pre{i}")],
            [Condition(lambda: True, name=f"inv{i}")],
            [Condition(lambda: False, name=f"post{i}")],
            _Running(f"act{i}"),
            name=f"skill{i}",
        )

    return Parallel("skills", [skill(i) for i in range(10)], success_threshold=-1, failure_threshold=1)


def ours_scripted10() -> Node:
    def group(i: int) -> list[Node]:
        return [
            Script("x := 1", name=f"set{i}"),
            ScriptCondition("x > 0 && mode == 'auto'", name=f"check{i}"),
            AlwaysSuccess(f"act{i}").set_conditions(skip_if="x < 0"),
        ]

    tree = Sequence("scripted", [n for i in range(10) for n in group(i)])
    tree.setup(Blackboard({"x": 0, "mode": "auto"}))
    return tree


# -- the same trees in py_trees ----------------------------------------------------------------
def _pt_condition(name: str, fn: Callable[[], bool]) -> Any:
    class _Cond(py_trees.behaviour.Behaviour):  # type: ignore[misc,name-defined]
        def update(self) -> Any:
            return py_trees.common.Status.SUCCESS if fn() else py_trees.common.Status.FAILURE

    return _Cond(name)


def pt_sequence100() -> Any:
    return py_trees.composites.Sequence(
        "seq", memory=True, children=[py_trees.behaviours.Success(f"s{i}") for i in range(100)]
    )


def pt_parallel100() -> Any:
    return py_trees.composites.Parallel(
        "par",
        policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False),
        children=[py_trees.behaviours.Running(f"r{i}") for i in range(100)],
    )


def pt_skills10() -> Any:
    def skill(i: int) -> Any:
        guarded = py_trees.composites.Sequence(
            f"guarded{i}",
            memory=False,
            children=[_pt_condition(f"inv{i}", lambda: True), py_trees.behaviours.Running(f"act{i}")],
        )
        run = py_trees.composites.Sequence(
            f"run{i}", memory=True, children=[_pt_condition(f"pre{i}", lambda: True), guarded]
        )
        return py_trees.composites.Selector(
            f"skill{i}", memory=False, children=[_pt_condition(f"post{i}", lambda: False), run]
        )

    return py_trees.composites.Parallel(
        "skills",
        policy=py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=False),
        children=[skill(i) for i in range(10)],
    )


def pt_scripted10() -> Any:
    bb = py_trees.blackboard.Client(name="bench")
    bb.register_key("x", access=py_trees.common.Access.WRITE)
    bb.register_key("mode", access=py_trees.common.Access.WRITE)
    bb.x = 0
    bb.mode = "auto"
    cmp = py_trees.common.ComparisonExpression

    def group(i: int) -> list[Any]:
        return [
            py_trees.behaviours.SetBlackboardVariable(f"set{i}", "x", 1, overwrite=True),
            py_trees.behaviours.CheckBlackboardVariableValues(
                f"check{i}", [cmp("x", 0, operator.gt), cmp("mode", "auto", operator.eq)], operator.and_
            ),
            py_trees.composites.Selector(
                f"skip{i}",
                memory=False,
                children=[
                    py_trees.behaviours.CheckBlackboardVariableValue(f"x<0 {i}", cmp("x", 0, operator.lt)),
                    py_trees.behaviours.Success(f"act{i}"),
                ],
            ),
        ]

    return py_trees.composites.Sequence(
        "scripted", memory=True, children=[n for i in range(10) for n in group(i)]
    )


# -- timing ----------------------------------------------------------------------------------
def time_per_tick(tick: Callable[[], Any], ticks: int, repeats: int) -> float:
    """Best of ``repeats`` runs of ``ticks`` ticks, in microseconds per tick."""
    for _ in range(min(ticks, 50)):
        tick()  # warm up (and bring the tree into its steady state)
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(ticks):
            tick()
        best = min(best, (time.perf_counter() - t0) / ticks * 1e6)
    return best


CASES: list[tuple[str, Callable[[], Node], Callable[[], Any], int]] = [
    ("sequence100_us", ours_sequence100, pt_sequence100, 101),
    ("parallel100_us", ours_parallel100, pt_parallel100, 101),
    ("skills10_us", ours_skills10, pt_skills10, 61),
    ("scripted10_us", ours_scripted10, pt_scripted10, 31),
]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small run (smoke test)")
    ap.add_argument("--ticks", type=int, default=None, help="ticks per repeat")
    ap.add_argument("--repeats", type=int, default=None)
    args = ap.parse_args(argv)
    ticks = args.ticks or (20 if args.quick else 2000)
    repeats = args.repeats or (1 if args.quick else 5)

    figures = []
    rows = []
    for name, ours_factory, pt_factory, nodes in CASES:
        ours_tree = ours_factory().setup()
        pt_tree = pt_factory() if py_trees is not None else None
        ours_us = pt_us = None
        # interleave ours and the baseline so both see the same machine state
        for _ in range(repeats):
            o = time_per_tick(ours_tree.tick, ticks, 1)
            ours_us = o if ours_us is None else min(ours_us, o)
            if pt_tree is not None:
                p = time_per_tick(pt_tree.tick_once, ticks, 1)
                pt_us = p if pt_us is None else min(pt_us, p)
        assert ours_us is not None
        figures.append(figure(name, ours_us, "us", baseline=pt_us, baseline_name="py_trees", digits=3))
        rows.append((name, nodes, ours_us, pt_us))

    print(
        f"bt_tick: {ticks} ticks x {repeats} repeats, python {platform.python_version()}, {os.cpu_count()} cpus"
    )
    print(
        f"{'tree':<16}{'nodes':>6}{'ours us/tick':>14}{'us/node':>9}{'py_trees us/tick':>18}{'us/node':>9}{'speedup':>9}"
    )
    for name, nodes, o, p in rows:
        ps = f"{p:18.2f}{p / nodes:9.3f}{p / o:8.1f}x" if p is not None else f"{'n/a':>18}{'':9}{'':9}"
        print(f"{name:<16}{nodes:>6}{o:14.2f}{o / nodes:9.3f}{ps}")
    emit("bt_tick", figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
