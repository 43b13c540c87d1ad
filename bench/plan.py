#!/usr/bin/env python3
"""Benchmark: planning time against the number of available skills (10, 100, 1000).

The synthetic library has N skills in N/5 chains, each 5 deep: skill c.k achieves ``c.p<k>`` and
needs ``c.p<k+1>`` as its precondition (the last needs nothing); each chain's head also has the
invariant ``c.ok``, which the chain's last skill achieves too; priorities and costs vary, so the
achiever index sorts. Goals: the head predicate ``c.p0`` of every chain, nothing known true, so
``plan()`` expands the whole library (N Skill_BTs and more: the worst case).

Per size the fastest of several repetitions is reported (garbage collection off while timing,
as timeit does):

- ``plan_ms_N``: a fresh SkillLibrary from the descriptions (its achiever index built on first
  use) plus the eager ``plan()`` of all goals;
- shown in the table only: one goal planned against the same library (the cost of the library
  size alone), and the run-time Planner (``build()`` plus ticks until every goal's
  chain is expanded and done, with instant skills), for comparison.

No baseline applies (``baseline`` null). Prints a table, then as its LAST line one JSON object
(README: Benchmarks). ``--quick`` runs one repetition (a smoke test, not a measurement).
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from report import emit, figure  # bench/report.py

from opcua_skills.planning import Planner, SkillDescription, SkillLibrary, plan  # noqa: E402
from opcua_skills.planning.testing import SimWorld  # noqa: E402

DEPTH = 5
SIZES = (10, 100, 1000)


def synthetic(n: int) -> list[SkillDescription]:
    """``n`` skills in ``n // DEPTH`` chains of DEPTH (n must be a multiple of DEPTH)."""
    out = []
    for c in range(n // DEPTH):
        for k in range(DEPTH):
            pre = (f"c{c}.p{k + 1}",) if k < DEPTH - 1 else ()
            out.append(
                SkillDescription(
                    f"Dev{c}",
                    f"S{k}",
                    pre=pre,
                    inv=(f"c{c}.ok",) if k == 0 else (),
                    post=(f"c{c}.p{k}", f"c{c}.ok") if k == DEPTH - 1 else (f"c{c}.p{k}",),
                    priority=k % 3,
                    cost=float(c % 7),
                )
            )
    return out


def count(tree: Any) -> int:
    return sum(1 for _ in tree.iterate())


def time_plan(descs: list[SkillDescription], goals: list[str], reps: int) -> tuple[float, int]:
    best = float("inf")
    nodes = 0
    for _ in range(reps):
        gc.collect()
        gc.disable()  # as timeit does: measure the planner, not the collector
        try:
            t0 = time.perf_counter()
            lib = SkillLibrary(descs)
            tree = plan(goals, lib)
            dt = time.perf_counter() - t0
        finally:
            gc.enable()
        best = min(best, dt)
        nodes = count(tree)
    return best * 1000.0, nodes


def time_runtime(descs: list[SkillDescription], goals: list[str], reps: int) -> tuple[float, int]:
    best = float("inf")
    ticks = 0
    for _ in range(reps):
        world = SimWorld()
        for d in descs:
            world.behave(d.key, ticks=0)
        gc.collect()
        gc.disable()
        try:
            t0 = time.perf_counter()
            root = Planner(SkillLibrary(descs), world, goals, depth_cap=DEPTH + 2).build()
            ticks = 0
            while True:
                ticks += 1
                if root.tick().value != "RUNNING" or ticks > 10_000:
                    break
            dt = time.perf_counter() - t0
        finally:
            gc.enable()
        best = min(best, dt)
    return best * 1000.0, ticks


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one repetition (smoke test)")
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args(argv)
    reps = 1 if args.quick else max(1, args.reps)

    rows = []
    figures = []
    for n in SIZES:
        descs = synthetic(n)
        goals = [f"c{c}.p0" for c in range(n // DEPTH)]
        ms, nodes = time_plan(descs, goals, reps)
        one_ms, _ = time_plan(descs, goals[:1], reps)
        rt_ms, ticks = time_runtime(descs, goals, reps)
        rows.append((n, len(goals), nodes, ms, ms * 1000.0 / n, one_ms, rt_ms, ticks))
        figures.append(figure(f"plan_ms_{n}", ms, "ms", digits=3))

    print(f"plan(): all chain heads as goals, chains {DEPTH} deep, nothing known true; best of {reps}")
    print(f"{'skills':>7} {'goals':>6} {'nodes':>7} {'plan ms':>9} {'us/skill':>9} {'1 goal ms':>10} {'runtime ms':>11} {'ticks':>6}")
    for n, g, nodes, ms, per, one_ms, rt_ms, ticks in rows:
        print(f"{n:>7} {g:>6} {nodes:>7} {ms:>9.3f} {per:>9.2f} {one_ms:>10.3f} {rt_ms:>11.3f} {ticks:>6}")
    print("1 goal ms: one chain's goal planned against the whole library (index build + 5 skills)")
    print("runtime ms: Planner.build() and ticks until done, instant simulated skills")
    ok = rows[-1][3] < 100.0
    print(f"target: 1000 skills planned in under 100 ms: {'met' if ok else 'NOT met'}")
    emit("plan", figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
