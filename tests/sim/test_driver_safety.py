"""The safety base: emergency stop, release, acknowledge (method and skill)."""

from __future__ import annotations

import pytest
from sim_rig import rig

from opcua_skills.drivers.base import MethodRefused, SkillFailure


async def test_trip_release_acknowledge() -> None:
    async with rig("safety") as r:
        assert r.holds("SafetyOk")
        await r.driver.method_function("TriggerEmergencyStop")()
        assert not r.holds("SafetyOk") and not r.holds("EStopReleased")
        assert r.state["TripCount"] == 1 and r.state["LastTrip"]
        with pytest.raises(MethodRefused) as refused:
            await r.driver.method_function("AcknowledgeSafety")()
        assert refused.value.status == "BadInvalidState"
        with pytest.raises(SkillFailure, match="still pressed"):
            await r.run("Acknowledge")
        await r.driver.method_function("ReleaseEmergencyStop")()
        assert r.holds("EStopReleased") and not r.holds("SafetyOk")  # released is not enough
        await r.driver.method_function("AcknowledgeSafety")()
        assert r.holds("SafetyOk")


async def test_acknowledge_skill_restores_safety() -> None:
    async with rig("safety") as r:
        r.driver.trip("light curtain")
        r.driver.release()
        t0 = r.clock.now()
        await r.run("Acknowledge")
        assert r.holds("SafetyOk") and r.driver.ok
        assert r.clock.now() - t0 >= r.spec.options["acknowledge_s"]
        assert r.state["LastTrip"] == "light curtain"
        assert r.spec.predicate("SafetyOk") == "safety.ok"
