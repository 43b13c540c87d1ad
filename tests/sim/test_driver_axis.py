"""The linear axis driver through the driver contract, on an accelerated clock."""

from __future__ import annotations

import asyncio
import math

import pytest
from sim_rig import DEVICES, Rig, rig

from opcua_skills.drivers.base import DeviceState, MethodRefused, SkillFailure
from opcua_skills.drivers.linear_axis import DRIVE_FAULT, FOLLOWING_ERROR, LinearAxis
from opcua_skills.model import load_device
from opcua_skills.sim import SimClock


async def powered(r: Rig) -> None:
    await r.run("PowerOn")
    assert r.holds("PoweredOn") and r.holds("NoError")


async def test_reaches_its_target_within_tolerance() -> None:
    async with rig("axis") as r:
        assert not r.holds("TargetSet")  # Target defaults to -1: not set
        await powered(r)
        t0 = r.clock.now()
        result = await r.run("MoveAbsolute", Target=0.6, Velocity=0.3)
        assert r.holds("TargetSet") and r.holds("AtTarget")
        assert result["ReachedPosition"] == pytest.approx(0.6, abs=0.0005)
        assert abs(r.state["Position"] - 0.6) <= 0.001
        assert not r.state["Moving"]
        # 0.6 m at 0.3 m/s with 2 m/s^2: about 2.15 s of simulated time
        assert 2.0 < r.clock.now() - t0 < 2.6
        await r.run("MoveAbsolute", Target=0.1, Velocity=0.5)
        assert r.holds("AtTarget") and r.state["Position"] == pytest.approx(0.1, abs=0.001)


async def test_never_exceeds_its_velocity_limit() -> None:
    async with rig("axis") as r:
        limit = r.spec.sim["max_velocity_m_s"]
        speeds = r.record(lambda: abs(r.driver.measured()[1]))
        await powered(r)
        await r.run("MoveAbsolute", Target=1.0, Velocity=limit)
        await r.run("MoveAbsolute", Target=0.0, Velocity=limit)
        assert max(speeds) == pytest.approx(limit, rel=0.01)  # it does go at full speed
        assert max(speeds) <= limit * (1 + 1e-6)
        speeds.clear()
        await r.run("MoveAbsolute", Target=0.5, Velocity=0.1)
        assert max(speeds) <= 0.1 * (1 + 1e-6)


async def test_blocked_motion_is_a_following_error() -> None:
    async with rig("axis") as r:
        await powered(r)
        await r.run("MoveAbsolute", Target=0.3)
        await r.driver.method_function("Block")(Blocked=True)
        assert r.state["Blocked"]
        with pytest.raises(SkillFailure, match="following error"):
            await r.run("MoveAbsolute", Target=0.8, Velocity=0.5)
        assert r.state["Error"] and r.state["ErrorCode"] == FOLLOWING_ERROR
        assert not r.holds("NoError") and not r.holds("AtTarget")
        assert r.state["Position"] < 0.31  # jammed where it stood
        await r.clock.sleep(0.2)
        assert abs(r.driver.measured()[1]) < 1e-3  # motion stopped
        assert r.state["PoweredOn"]  # a following error leaves the power on
        # free it, reset, move again
        await r.driver.method_function("Block")(Blocked=False)
        await r.run("Reset")
        assert r.holds("NoError") and r.state["ErrorCode"] == 0
        await r.run("MoveAbsolute", Target=0.8, Velocity=0.5)
        assert r.holds("AtTarget")


async def test_injected_fault_needs_reset_then_power_on() -> None:
    async with rig("axis") as r:
        await powered(r)
        ctx = r.ctx("MoveAbsolute", Target=0.9, Velocity=0.2)
        move = asyncio.ensure_future(r.driver.move_absolute(ctx))
        await r.clock.sleep(1.0)
        await r.driver.method_function("InjectFault")()
        with pytest.raises(SkillFailure, match="drive fault"):
            await move
        assert r.state["Error"] and r.state["ErrorCode"] == DRIVE_FAULT
        assert not r.state["PoweredOn"]
        assert not r.holds("NoError") and not r.holds("PoweredOn")
        stopped_at = r.state["Position"]
        await r.clock.sleep(0.5)
        assert r.state["Position"] == pytest.approx(stopped_at, abs=1e-3)  # the brake holds
        with pytest.raises(SkillFailure, match="Reset first"):
            await r.run("PowerOn")
        with pytest.raises(SkillFailure, match="error"):
            await r.run("MoveAbsolute", Target=0.9)
        await r.run("Reset")
        assert r.holds("NoError") and not r.holds("PoweredOn")
        with pytest.raises(SkillFailure, match="not powered"):
            await r.run("MoveAbsolute", Target=0.9)
        await r.run("PowerOn")
        await r.run("MoveAbsolute", Target=0.9)
        assert r.holds("AtTarget")


async def test_cancelling_a_move_stops_the_axis() -> None:
    async with rig("axis") as r:
        await powered(r)
        move = asyncio.ensure_future(r.run("MoveAbsolute", Target=1.0, Velocity=0.5))
        await r.clock.sleep(1.0)
        assert abs(r.driver.measured()[1]) > 0.4
        move.cancel()
        with pytest.raises(asyncio.CancelledError):
            await move
        await r.clock.sleep(0.4)  # 0.5 m/s at 2 m/s^2 stops within 0.25 s
        assert abs(r.driver.measured()[1]) < 1e-3
        here = r.state["Position"]
        assert 0.4 < here < 0.7
        await r.clock.sleep(0.5)
        assert r.state["Position"] == pytest.approx(here, abs=1e-4)
        assert not r.holds("AtTarget") and r.holds("NoError")


async def test_hold_pauses_and_unhold_resumes_the_move() -> None:
    async with rig("axis") as r:
        await powered(r)
        ctx = r.ctx("MoveAbsolute", Target=0.8, Velocity=0.4)
        move = asyncio.ensure_future(r.driver.move_absolute(ctx))
        await r.clock.sleep(0.5)
        ctx.hold()
        await r.clock.sleep(0.5)
        held_at = r.state["Position"]
        assert abs(r.driver.measured()[1]) < 1e-3 and not move.done()
        await r.clock.sleep(0.5)
        assert r.state["Position"] == pytest.approx(held_at, abs=1e-4)
        ctx.unhold()
        await move
        assert r.holds("AtTarget")


async def test_home_power_off_and_busy() -> None:
    async with rig("axis") as r:
        await powered(r)
        await r.run("MoveAbsolute", Target=0.2)
        assert not r.holds("AtHome")
        home = asyncio.ensure_future(r.run("Home"))
        await r.clock.sleep(0.1)
        with pytest.raises(SkillFailure, match="busy"):
            await r.run("MoveAbsolute", Target=0.5)
        await home
        assert r.holds("AtHome") and r.state["Homed"]
        await r.run("PowerOff")
        assert r.holds("PoweredOff") and not r.holds("PoweredOn")
        with pytest.raises(SkillFailure, match="no target"):
            await r.run("MoveAbsolute", Target=-1.0)


async def test_own_clock_from_the_device_file() -> None:
    """Given no SimClock, the driver runs on its own (real-time) clock and stops it again."""
    spec = load_device(DEVICES / "axis.yaml")
    driver = LinearAxis(spec, DeviceState(spec), None, sim={"speed": "max"})
    assert isinstance(driver.clock, SimClock) and driver.clock.speed == math.inf
    realtime = LinearAxis(spec, DeviceState(spec))
    assert isinstance(realtime.clock, SimClock) and realtime.clock.speed == 1.0
    await driver.start()
    try:
        assert driver.clock.running
        await driver.clock.sleep(1.0)
        assert driver.runtime.world is not None and driver.runtime.world.step_count >= 240
    finally:
        await driver.stop()
    assert not driver.clock.running
    with pytest.raises(MethodRefused):
        driver.set_blocked(True)
    assert list(driver.missing_functions()) == []
