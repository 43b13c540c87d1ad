"""The robot arm behind a real device server: a reachable point within 1 mm, an unreachable one refused."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from asyncua import Client, ua

from opcua_skills.codec import BAD_CONDITION_NOT_SATISFIED
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(90)]

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


async def test_robot_reaches_a_point_and_refuses_an_unreachable_one() -> None:
    spec = load_device(DEVICES / "robot.yaml")
    spec.sim["speed"] = "max"
    async with DeviceServer(spec) as robot, Client(robot.endpoint) as client:
        t = await client.get_namespace_index("urn:opcua-skills:types")
        d = await client.get_namespace_index("urn:opcua-skills:Robot")
        move = await client.nodes.objects.get_child([f"{d}:Robot", f"{t}:Skills", f"{d}:MoveTo"])
        start, state = await move.get_child("0:Start"), await move.get_child(f"{t}:StateCur")
        with pytest.raises(ua.UaStatusCodeError) as info:
            await move.call_method(start, 0.0, 0.0, 1.3)  # above the arm's reach
        assert info.value.code == BAD_CONDITION_NOT_SATISFIED
        assert await state.read_value() == 16
        assert "Reachable" in await (await move.get_child(f"{t}:LastRefusal")).read_value()
        await move.call_method(start, 0.45, -0.1, 0.5)
        for _ in range(1000):
            if await state.read_value() in (131072, 4):
                break
            await asyncio.sleep(0.01)
        assert await state.read_value() == 131072
        reached = await (await move.get_child(["0:FinalResultData", f"{d}:ReachedPosition"])).read_value()
        assert sum((a - b) ** 2 for a, b in zip(reached, [0.45, -0.1, 0.5], strict=True)) ** 0.5 <= 0.001


async def test_bug_a_postcondition_read_through_a_derived_value_is_judged_with_the_new_parameters() -> None:
    """MoveJoints' postcondition reads JointsError, which the driver derives from the Joints
    parameter: a Start with new Joints completed at once without moving, judged on the old ones."""
    spec = load_device(DEVICES / "robot.yaml")
    spec.sim["speed"] = "max"
    goal = [0.5, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]
    async with DeviceServer(spec) as robot, Client(robot.endpoint) as client:
        t = await client.get_namespace_index("urn:opcua-skills:types")
        d = await client.get_namespace_index("urn:opcua-skills:Robot")
        move = await client.nodes.objects.get_child([f"{d}:Robot", f"{t}:Skills", f"{d}:MoveJoints"])
        start, state = await move.get_child("0:Start"), await move.get_child(f"{t}:StateCur")
        await move.call_method(start, ua.Variant(goal, ua.VariantType.Double), 1.5)
        for _ in range(1000):
            if await state.read_value() in (131072, 4):
                break
            await asyncio.sleep(0.01)
        assert await state.read_value() == 131072
        joints = robot.state.get("JointPositions")
        assert max(abs(a - b) for a, b in zip(joints, goal, strict=True)) <= 0.001
