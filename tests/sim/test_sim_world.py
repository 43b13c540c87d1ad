"""SimWorld, the set-point generator, the machine models and the IK, without drivers."""

from __future__ import annotations

import math
import random
import subprocess
import sys

import pytest
from sim_rig import DEVICES

from opcua_skills.model import load_device
from opcua_skills.sim.kinematics import IkSolver
from opcua_skills.sim.models import HARD_STOP_MARGIN, build_linear_axis, load_arm
from opcua_skills.sim.profile import Ramp
from opcua_skills.sim.world import SimWorld, pb

DT = 1.0 / 240.0


def test_import_and_connect_print_no_banner() -> None:
    code = "from opcua_skills.sim import SimWorld; w = SimWorld(); w.close(); print('done')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "done\n"
    assert "pybullet" not in out.stderr


def test_each_world_is_its_own_client() -> None:
    a, b = SimWorld(DT), SimWorld(DT)
    try:
        assert a.client != b.client
        a.load_urdf("kuka_iiwa/model.urdf", useFixedBase=True)
        assert pb.getNumBodies(physicsClientId=a.client) == 1
        assert pb.getNumBodies(physicsClientId=b.client) == 0
    finally:
        a.close()
        b.close()
    a.close()  # idempotent
    assert a.closed
    with pytest.raises(RuntimeError):
        a.step()


def test_ramp_respects_its_limits_and_lands_on_the_goal() -> None:
    ramp = Ramp(0.0, max_velocity=0.5, max_acceleration=2.0)
    ramp.move_to(1.0)
    steps, top, previous = 0, 0.0, 0.0
    while not ramp.done:
        ramp.advance(DT)
        steps += 1
        top = max(top, abs(ramp.velocity))
        assert abs(ramp.velocity - previous) <= 3 * 2.0 * DT  # the last step snaps to rest
        previous = ramp.velocity
    assert ramp.position == 1.0
    assert top <= 0.5
    assert steps * DT == pytest.approx(0.5 / 2.0 + 1.0 / 0.5, abs=0.02)  # trapezoid: v/a + d/v
    ramp.move_to(0.0)
    for _ in range(60):
        ramp.advance(DT)
    ramp.stop()
    stopped_at = ramp.goal
    for _ in range(240):
        ramp.advance(DT)
    assert ramp.done and ramp.position == stopped_at


def test_axis_hard_stops_lie_just_outside_the_stroke() -> None:
    with SimWorld(DT) as world:
        axis = build_linear_axis(world, stroke=0.5)
        for _ in range(480):
            axis.drive(0.5, 200.0)
            world.step()
        position, velocity = axis.position()
        assert position == pytest.approx(0.5 + HARD_STOP_MARGIN, abs=1e-3)
        assert abs(velocity) < 1e-3


def test_ik_reaches_every_point_of_the_reachable_region() -> None:
    """The robot's Reachable condition promises that IK converges; check it on 150 points."""
    spec = load_device(DEVICES / "robot.yaml")
    reachable = spec.compiled_conditions()["Reachable"]
    home = spec.sim["home_pose_rad"]
    solver = IkSolver(home)
    rng = random.Random(5)
    try:
        tried = 0
        while tried < 150:
            x, y, z = rng.uniform(-0.9, 0.9), rng.uniform(-0.9, 0.9), rng.uniform(0.0, 1.3)
            if not reachable.truth({"MoveTo.X": x, "MoveTo.Y": y, "MoveTo.Z": z}):
                continue
            tried += 1
            result = solver.solve([x, y, z], home)
            assert result.error < 1e-4, (x, y, z, result)
            for q, lo, hi in zip(result.joints, solver.arm.lower, solver.arm.upper, strict=True):
                assert lo <= q <= hi
            assert math.dist(solver.forward(result.joints), (x, y, z)) < 1e-4
    finally:
        solver.close()


def test_arm_model_holds_its_pose_under_gravity() -> None:
    with SimWorld(DT) as world:
        pose = [0.3, 0.7, -0.2, -1.1, 0.1, 0.9, 0.0]
        arm = load_arm(world, pose)
        for _ in range(240):
            world.step()
        q, _ = arm.joint_positions()
        assert max(abs(a - b) for a, b in zip(q, pose, strict=True)) < 1e-3


def test_gui_without_a_display_falls_back_to_direct(monkeypatch: pytest.MonkeyPatch,
                                                    caplog: pytest.LogCaptureFixture) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    world = SimWorld(gui=True)
    try:
        assert world.gui is False and world.client >= 0
        assert "no display" in caplog.text
    finally:
        world.close()
