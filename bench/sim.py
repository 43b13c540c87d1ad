#!/usr/bin/env python3
"""Benchmark: real-time factor of the simulated axis + robot, and the drift of real-time mode.

(a) realtime_factor: simulated seconds per wall second of the axis and robot drivers stepping
    their pybullet worlds through one accelerated SimClock (speed "max") on an asyncio loop,
    with a workload (the axis moving back and forth, the robot alternating MoveTo targets),
    against the baseline "pybullet alone": a plain loop of stepSimulation over the same two
    models in two DIRECT clients. Repeated alternately; medians reported.
    ``--servers`` runs each driver inside a running OPC UA DeviceServer (127.0.0.1, port from
    the OS), publishing its state, so the factor includes the servers' work on the same loop.
(b) realtime_drift_pct: both drivers on a real-time SimClock (speed 1.0) doing the same
    workload for N simulated seconds; |wall - simulated| / simulated * 100 over that window.
    The largest lag behind the schedule seen on the way is in the table.

Prints a table, then as its LAST line one JSON object (README: Benchmarks).
``--quick`` is a small run (a smoke test, not a measurement).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from report import emit, figure  # bench/report.py

from opcua_skills.drivers.base import DeviceState, SkillContext, SkillFailure  # noqa: E402
from opcua_skills.drivers.linear_axis import LinearAxis  # noqa: E402
from opcua_skills.drivers.robot_arm import RobotArm  # noqa: E402
from opcua_skills.model import DeviceSpec, load_device  # noqa: E402
from opcua_skills.sim import SimClock, SimWorld  # noqa: E402
from opcua_skills.sim.models import build_linear_axis, load_arm  # noqa: E402

DEVICES = Path(__file__).resolve().parent.parent / "opcua_skills" / "devices"
ROBOT_TARGETS = [(0.5, 0.2, 0.4), (-0.3, 0.5, 0.7), (0.1, -0.6, 0.2), (0.6, 0.0, 0.6)]


def baseline_factor(sim_seconds: float, dt: float) -> float:
    """pybullet alone: the same two models, a plain loop of stepSimulation."""
    axis_world, arm_world = SimWorld(dt), SimWorld(dt)
    try:
        build_linear_axis(axis_world)
        load_arm(arm_world, load_device(DEVICES / "robot.yaml").sim["home_pose_rad"])
        steps = round(sim_seconds / dt)
        t0 = time.perf_counter()
        for _ in range(steps):
            axis_world.step()
            arm_world.step()
        return steps * dt / (time.perf_counter() - t0)
    finally:
        axis_world.close()
        arm_world.close()


def context(spec: DeviceSpec, state: DeviceState, clock: SimClock, skill: str, **params: Any) -> SkillContext:
    values = {n: p.default for n, p in spec.skills[skill].parameters.items()}
    values.update(params)
    state.update({f"{skill}.{n}": v for n, v in values.items()})
    return SkillContext(skill, values, state, clock)


async def workload(axis: LinearAxis, robot: RobotArm, clock: SimClock) -> None:
    """Forever: the axis shuttles 0.1 <-> 0.9 m; the robot visits its targets in turn."""

    async def shuttle() -> None:
        await axis.power_on(context(axis.spec, axis.state, clock, "PowerOn"))
        target = 0.9
        while True:
            await axis.move_absolute(context(axis.spec, axis.state, clock, "MoveAbsolute", Target=target, Velocity=0.5))
            target = 1.0 - target

    async def visit() -> None:
        i = 0
        while True:
            x, y, z = ROBOT_TARGETS[i % len(ROBOT_TARGETS)]
            with contextlib.suppress(SkillFailure):
                await robot.move_to(context(robot.spec, robot.state, clock, "MoveTo", X=x, Y=y, Z=z, Velocity=1.5))
            i += 1

    await asyncio.gather(shuttle(), visit())


@contextlib.asynccontextmanager
async def devices(clock: SimClock, servers: bool) -> AsyncIterator[tuple[LinearAxis, RobotArm]]:
    """The axis and robot drivers on ``clock``, started (inside DeviceServers with ``servers``)."""
    axis_spec, robot_spec = load_device(DEVICES / "axis.yaml"), load_device(DEVICES / "robot.yaml")
    axis = LinearAxis(axis_spec, DeviceState(axis_spec), clock)
    robot = RobotArm(robot_spec, DeviceState(robot_spec), clock)
    async with contextlib.AsyncExitStack() as stack:
        if servers:
            from opcua_skills.server import DeviceServer

            for driver in (axis, robot):
                await stack.enter_async_context(DeviceServer(driver.spec, driver))
        else:
            for driver in (axis, robot):
                await driver.start()
                stack.push_async_callback(driver.stop)
        yield axis, robot


async def ours_factor(sim_seconds: float, servers: bool) -> float:
    clock = SimClock(speed=math.inf)
    async with devices(clock, servers) as (axis, robot):
        work = asyncio.ensure_future(workload(axis, robot, clock))
        try:
            await clock.sleep(0.05)  # started and moving
            t0, s0 = time.perf_counter(), clock.now()
            await clock.sleep(sim_seconds)
            factor = (clock.now() - s0) / (time.perf_counter() - t0)
        finally:
            work.cancel()
            await asyncio.gather(work, return_exceptions=True)
    await clock.stop()
    return factor


async def drift(sim_seconds: float, servers: bool) -> tuple[float, float]:
    """(drift %, largest lag ms) of real-time mode over ``sim_seconds``.

    Both are measured against the clock's own schedule (``SimClock.lag``), after a settling
    second in which start-up work (building address spaces) may have delayed it.
    """
    clock = SimClock(speed=1.0)
    async with devices(clock, servers) as (axis, robot):
        work = asyncio.ensure_future(workload(axis, robot, clock))
        try:
            await clock.sleep(1.0)
            t0, s0, lag0 = time.perf_counter(), clock.now(), clock.lag()
            worst = 0.0
            end = s0 + sim_seconds
            while clock.now() < end - 1e-9:
                await clock.sleep(min(0.25, end - clock.now()))
                worst = max(worst, abs(clock.lag()))
            wall, sim = time.perf_counter() - t0, clock.now() - s0
        finally:
            work.cancel()
            await asyncio.gather(work, return_exceptions=True)
    await clock.stop()
    # wall - sim over the window, corrected for the lag the window started with
    return abs(wall - sim - lag0) / sim * 100.0, worst * 1000.0


async def run(factor_seconds: float, repeats: int, drift_seconds: float, servers: bool) -> dict[str, Any]:
    dt = 1.0 / 240.0
    ours, base = [], []
    for _ in range(repeats):  # alternate, so that both see the same machine noise
        base.append(baseline_factor(factor_seconds, dt))
        ours.append(await ours_factor(factor_seconds, servers))
    drift_pct, lag_ms = await drift(drift_seconds, servers)
    return {"ours": statistics.median(ours), "baseline": statistics.median(base), "drift_pct": drift_pct,
            "lag_ms": lag_ms}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small run (smoke test)")
    ap.add_argument("--servers", action="store_true", help="run the drivers inside OPC UA device servers")
    ap.add_argument("--seconds", type=float, help="simulated seconds per factor measurement")
    ap.add_argument("--repeats", type=int, help="alternating repetitions of the factor measurement")
    ap.add_argument("--drift-seconds", type=float, help="simulated seconds of the real-time drift run")
    args = ap.parse_args(argv)
    logging.getLogger("asyncua").setLevel(logging.ERROR)
    seconds = args.seconds or (1.0 if args.quick else 20.0)
    repeats = args.repeats or (1 if args.quick else 5)
    drift_seconds = args.drift_seconds or (2.0 if args.quick else 60.0)
    r = asyncio.run(run(seconds, repeats, drift_seconds, args.servers))
    where = "in device servers" if args.servers else "drivers on one loop"
    print(f"sim: axis + robot, {seconds:g} s simulated x {repeats} repeats ({where}); drift over "
          f"{drift_seconds:g} s; python {platform.python_version()}, {os.cpu_count()} cpus")
    print(f"{'figure':<22}{'ours':>12}{'pybullet alone':>16}{'ratio':>8}")
    print(f"{'realtime_factor (x)':<22}{r['ours']:12.1f}{r['baseline']:16.1f}{r['ours'] / r['baseline']:8.2f}")
    print(f"{'realtime_drift (%)':<22}{r['drift_pct']:12.3f}{'-':>16}")
    print(f"{'largest lag (ms)':<22}{r['lag_ms']:12.2f}{'-':>16}")
    figures = [
        figure("realtime_factor", r["ours"], "x", baseline=r["baseline"], baseline_name="pybullet alone",
               better="higher", digits=2),
        figure("realtime_drift_pct", r["drift_pct"], "%"),
    ]
    emit("sim", figures)  # the figures JSON (README: Benchmarks), last line
    return 0


if __name__ == "__main__":
    sys.exit(main())
