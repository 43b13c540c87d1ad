"""The simulated machines: a linear axis built from a generated URDF, and the KUKA iiwa.

Shared by the drivers, by ``bench/sim.py`` (which steps the same models without drivers) and
by the dashboard's picture (``web/render.py``), which builds them through the drivers'
``build_model`` and poses them from the published state (``DeviceModel`` names the parts).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

from .world import SimWorld, pb

__all__ = ["AxisModel", "ArmModel", "DeviceModel", "build_linear_axis", "load_arm", "IIWA_URDF"]

IIWA_URDF = "kuka_iiwa/model.urdf"
HARD_STOP_MARGIN = 0.01
"""The hard end stops (URDF joint limits) lie this far outside the stroke (the soft limits)."""

_AXIS_URDF = """<?xml version="1.0"?>
<robot name="linear_axis">
  <link name="rail">
    <inertial><origin xyz="{rail_center} 0 0"/><mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <collision><origin xyz="{rail_center} 0 -0.03"/><geometry><box size="{rail_length} 0.08 0.02"/></geometry></collision>
    <visual><origin xyz="{rail_center} 0 -0.03"/><geometry><box size="{rail_length} 0.08 0.02"/></geometry>
      <material name="rail"><color rgba="0.55 0.57 0.6 1"/></material></visual>
  </link>
  <link name="carriage">
    <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/></inertial>
    <collision><origin xyz="0 0 0"/><geometry><box size="{length} 0.1 0.04"/></geometry></collision>
    <visual><origin xyz="0 0 0"/><geometry><box size="{length} 0.1 0.04"/></geometry>
      <material name="carriage"><color rgba="0.95 0.6 0.1 1"/></material></visual>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="rail"/><child link="carriage"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="{lower}" upper="{upper}" effort="{force}" velocity="{velocity}"/>
    <dynamics damping="0" friction="0"/>
  </joint>
</robot>
"""


@dataclass
class DeviceModel:
    """A device's parts in a world, by the names its device file's ``picture:`` block uses:
    joint groups (body, joint indices in order) and movable bodies (posed by position)."""

    joints: dict[str, tuple[int, list[int]]] = field(default_factory=dict)
    bodies: dict[str, int] = field(default_factory=dict)


@dataclass
class AxisModel:
    """A rail (fixed base) with a carriage on prismatic joint 0 along world x."""

    world: SimWorld
    body: int
    stroke: float
    carriage_length: float
    joint: int = 0
    obstacles: list[int] = field(default_factory=list)

    def position(self) -> tuple[float, float]:
        """Measured (position m, velocity m/s) of the carriage."""
        pos, vel, *_ = pb.getJointState(self.body, self.joint, physicsClientId=self.world.client)
        return float(pos), float(vel)

    def drive(self, velocity: float, force: float) -> None:
        """Velocity control of the joint with at most ``force`` newtons."""
        pb.setJointMotorControl2(self.body, self.joint, pb.VELOCITY_CONTROL, targetVelocity=velocity,
                                 force=force, physicsClientId=self.world.client)

    def block(self, gap: float = 0.005) -> None:
        """Put two static blocks ``gap`` metres either side of the carriage: it is jammed."""
        self.unblock()
        x, _ = self.position()
        half, size = self.carriage_length / 2, 0.02
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[size / 2, 0.05, 0.02],
                                        physicsClientId=self.world.client)
        for side in (-1.0, 1.0):
            centre = x + side * (half + gap + size / 2)
            self.obstacles.append(pb.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape,
                                                     basePosition=[centre, 0, 0],
                                                     physicsClientId=self.world.client))

    def unblock(self) -> None:
        for body in self.obstacles:
            pb.removeBody(body, physicsClientId=self.world.client)
        self.obstacles.clear()


def build_linear_axis(world: SimWorld, stroke: float = 1.0, max_force: float = 200.0,
                      max_velocity: float = 0.5, carriage_mass: float = 5.0,
                      carriage_length: float = 0.15, position: float = 0.0) -> AxisModel:
    """Generate the axis URDF (hard stops just outside 0..stroke), load it fixed, place the carriage."""
    urdf = _AXIS_URDF.format(
        rail_center=stroke / 2, rail_length=stroke + carriage_length * 2, mass=carriage_mass,
        inertia=carriage_mass * carriage_length**2 / 12, length=carriage_length, stroke=stroke,
        force=max_force, velocity=max_velocity, lower=-HARD_STOP_MARGIN, upper=stroke + HARD_STOP_MARGIN,
    )
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="opcua_skills_axis_")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(urdf)
        body = world.load_urdf(path, basePosition=[0, 0, 0], useFixedBase=True)
    finally:
        os.unlink(path)
    model = AxisModel(world, body, stroke, carriage_length)
    pb.resetJointState(body, 0, position, physicsClientId=world.client)
    # release the default velocity motor so that the driver's law (or the brake) decides
    model.drive(0.0, max_force)
    return model


@dataclass
class ArmModel:
    """A fixed-base serial arm: its revolute joints, limits and end-effector link."""

    world: SimWorld
    body: int
    joints: list[int]
    lower: list[float]
    upper: list[float]
    max_force: list[float]
    tcp_link: int

    def joint_positions(self) -> tuple[list[float], list[float]]:
        states = pb.getJointStates(self.body, self.joints, physicsClientId=self.world.client)
        return [float(s[0]) for s in states], [float(s[1]) for s in states]

    def tcp(self) -> list[float]:
        """World position of the end-effector link frame (m)."""
        state = pb.getLinkState(self.body, self.tcp_link, computeForwardKinematics=True,
                                physicsClientId=self.world.client)
        return [float(v) for v in state[4]]

    def set_joints(self, q: list[float]) -> None:
        """Teleport (no dynamics): for initial poses and kinematic computations."""
        for j, value in zip(self.joints, q, strict=True):
            pb.resetJointState(self.body, j, value, 0.0, physicsClientId=self.world.client)

    def command(self, q: list[float], qd: list[float], gain: float = 0.3, velocity_gain: float = 1.0) -> None:
        """Joint position control toward ``q`` with feed-forward velocity ``qd``."""
        n = len(self.joints)
        pb.setJointMotorControlArray(self.body, self.joints, pb.POSITION_CONTROL, targetPositions=q,
                                     targetVelocities=qd, forces=self.max_force, positionGains=[gain] * n,
                                     velocityGains=[velocity_gain] * n, physicsClientId=self.world.client)


def load_arm(world: SimWorld, pose: list[float] | None = None, urdf: str = IIWA_URDF) -> ArmModel:
    """Load a fixed-base arm (default: the KUKA LBR iiwa 7 from pybullet_data) at the origin, in ``pose``.

    Its revolute joints are the arm's joints; the last one's link is the TCP.
    """
    body = world.load_urdf(urdf, basePosition=[0, 0, 0], useFixedBase=True)
    joints, lower, upper, force = [], [], [], []
    for j in range(pb.getNumJoints(body, physicsClientId=world.client)):
        info = pb.getJointInfo(body, j, physicsClientId=world.client)
        if info[2] == pb.JOINT_REVOLUTE:
            joints.append(j)
            lower.append(float(info[8]))
            upper.append(float(info[9]))
            force.append(float(info[10]) or 300.0)
    arm = ArmModel(world, body, joints, lower, upper, force, tcp_link=joints[-1])
    if pose is not None:
        arm.set_joints(pose)
    arm.command(arm.joint_positions()[0], [0.0] * len(joints))
    return arm
