"""The robot arm driver (KUKA iiwa) through the driver contract, on an accelerated clock."""

from __future__ import annotations

import asyncio
import math

import pytest
from sim_rig import rig

from opcua_skills.drivers.base import SkillFailure

REACHABLE = [(0.5, 0.2, 0.4), (-0.3, 0.5, 0.7), (0.1, -0.6, 0.2)]
UNREACHABLE = [
    (1.0, 0.0, 0.36),  # beyond the reach
    (0.0, 0.0, 0.5),  # on the base axis
    (0.2, 0.0, 0.4),  # too close to the shoulder
    (0.6, 0.0, 0.02),  # below the table
    (-0.7, -0.7, 0.9),  # beyond the reach diagonally
]


async def test_reaches_a_reachable_point_within_a_millimetre() -> None:
    async with rig("robot") as r:
        for x, y, z in REACHABLE:
            ctx = r.ctx("MoveTo", X=x, Y=y, Z=z, Velocity=1.5)
            assert r.holds("Reachable") and not r.holds("AtTarget")
            result = await r.driver.move_to(ctx)
            assert r.holds("AtTarget")
            assert math.dist(result["ReachedPosition"], (x, y, z)) < 1e-3
            assert math.dist(r.state["TcpPosition"], (x, y, z)) < 1e-3
            assert not r.state["Moving"]


@pytest.mark.parametrize("target", UNREACHABLE)
async def test_reachability_condition_is_false_for_unreachable_points(target: tuple[float, float, float]) -> None:
    async with rig("robot") as r:
        x, y, z = target
        r.ctx("MoveTo", X=x, Y=y, Z=z)
        assert not r.holds("Reachable")


async def test_move_joints_and_home() -> None:
    async with rig("robot") as r:
        assert r.holds("AtHome") and r.holds("JointsAtTarget")
        goal = [0.4, 0.8, -0.3, -1.0, 0.2, 1.2, 0.5]
        r.ctx("MoveJoints", Joints=goal)
        # the condition reads the parameter at once, not at the next sample
        assert not r.holds("JointsAtTarget")
        result = await r.run("MoveJoints", Joints=goal, Velocity=1.0)
        assert r.holds("JointsAtTarget") and not r.holds("AtHome")
        assert max(abs(a - b) for a, b in zip(result["ReachedJoints"], goal, strict=True)) < 1e-3
        await r.run("Home")
        assert r.holds("AtHome")


async def test_joint_velocity_stays_within_the_limit() -> None:
    async with rig("robot") as r:
        arm = r.driver.arm
        speeds = r.record(lambda: max(abs(v) for v in arm.joint_positions()[1]))
        await r.run("MoveJoints", Joints=[1.5, 0.2, 0.0, -1.5, 0.0, 0.5, 0.0], Velocity=0.8)
        assert 0.7 < max(speeds) < 0.8 * 1.05


async def test_joint_limits_are_refused() -> None:
    async with rig("robot") as r:
        with pytest.raises(SkillFailure, match="joint 2"):
            await r.run("MoveJoints", Joints=[0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0])
        assert r.holds("AtHome")


async def test_cancelling_a_move_stops_the_arm() -> None:
    async with rig("robot") as r:
        move = asyncio.ensure_future(r.run("MoveJoints", Joints=[2.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0], Velocity=1.0))
        await r.clock.sleep(0.8)
        assert r.state["Moving"]
        move.cancel()
        with pytest.raises(asyncio.CancelledError):
            await move
        await r.clock.sleep(1.0)
        first = r.state["JointPositions"][0]
        assert 0.3 < first < 1.6
        await r.clock.sleep(0.5)
        assert r.state["JointPositions"][0] == pytest.approx(first, abs=1e-3)
        assert not r.state["Moving"]
