"""Robot arm driver: the KUKA LBR iiwa from pybullet_data, IK and joint position control.

Skills (``devices/robot.yaml``): ``MoveTo(X, Y, Z, Velocity)`` (Cartesian target, inverse
kinematics to < 0.01 mm in the kinematic model, then a joint move; ends with the real TCP within
``sim.tcp_tolerance_m``), ``MoveJoints(Joints[7], Velocity)``, ``Home``. The precondition of
MoveTo, ``Reachable``, is a condition over the parameters (a shell around the shoulder); the
driver still fails a MoveTo whose IK misses by more than 0.5 mm.

Motion: one scalar ``Ramp`` moves all joints along the straight joint-space line from start to
goal, each joint within ``sim.max_joint_velocity_rad_s`` (and the skill's Velocity) and the
acceleration limit; pybullet POSITION_CONTROL tracks the set-points with feed-forward velocity.
Halting (cancelling the skill) or holding decelerates along the path to rest.

State: ``JointPositions``, ``TcpPosition`` and ``TcpX/Y/Z`` (the condition language has no
indexing), ``HomeError`` and ``JointsError`` (largest deviation from the home pose and from the
``MoveJoints.Joints`` parameter; the latter is recomputed the moment that parameter changes).

Clock: as for every simulated driver (see ``opcua_skills.sim.runtime``): a ``SimClock`` given is
shared, anything else is replaced by the device's own clock from ``sim:``; servers must use
``driver.clock``. The IK works on a second, kinematics-only pybullet client that is never stepped.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

from pydantic import Field

from ..model import DeviceSpec
from ..sim.kinematics import IkSolver
from ..sim.models import ArmModel, DeviceModel, load_arm
from ..sim.profile import Ramp
from ..sim.world import SimWorld
from .base import DeviceState, SkillContext, SkillFailure
from .simulated import SimSpec, SimulatedDriver

__all__ = ["DRIVER", "ArmSim", "RobotArm"]

DEFAULT_HOME = [0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]
IK_ACCEPT_M = 0.0005


class ArmSim(SimSpec):
    """The ``sim:`` block of a robot arm (``devices/robot.yaml`` explains each key)."""

    home_pose_rad: list[float] = Field(default_factory=lambda: list(DEFAULT_HOME), min_length=7, max_length=7)
    max_joint_velocity_rad_s: float = Field(default=1.5, gt=0)
    max_joint_acceleration_rad_s2: float = Field(default=3.0, gt=0)
    position_gain: float = Field(default=0.3, gt=0)
    velocity_gain: float = Field(default=1.0, gt=0)
    ik_tolerance_m: float = Field(default=1e-5, gt=0)
    tcp_tolerance_m: float = Field(default=0.0002, gt=0)
    joint_tolerance_rad: float = Field(default=0.0002, gt=0)
    settle_timeout_s: float = Field(default=2.0, gt=0)


class RobotArm(SimulatedDriver):
    """The driver behind ``devices/robot.yaml`` (see the module docstring)."""

    sim_spec = ArmSim
    sim: ArmSim
    model_joints: ClassVar[Mapping[str, str]] = {"arm": "the arm's revolute joints, base to flange (rad)"}
    requires: ClassVar[Mapping[str, str]] = {"JointPositions": "Double", "TcpPosition": "Double", "TcpX": "Double", "TcpY": "Double", "TcpZ": "Double",
                "Moving": "Boolean", "HomeError": "Double", "JointsError": "Double"}

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: object | None = None, *,
                 sim: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, state, clock, sim=sim)
        opts = self.sim
        self.home_pose = list(opts.home_pose_rad)
        self.max_velocity = opts.max_joint_velocity_rad_s
        self.max_acceleration = opts.max_joint_acceleration_rad_s2
        self.position_gain = opts.position_gain
        self.velocity_gain = opts.velocity_gain
        self.ik_tolerance = opts.ik_tolerance_m
        self.tcp_tolerance = opts.tcp_tolerance_m
        self.joint_tolerance = opts.joint_tolerance_rad
        self.settle_timeout = opts.settle_timeout_s
        self.arm: ArmModel | None = None
        self.ik: IkSolver | None = None
        self._q = list(self.home_pose)
        self._qd = [0.0] * len(self.home_pose)
        self._tcp = [0.0, 0.0, 0.0]
        self._start = list(self.home_pose)
        self._goal = list(self.home_pose)
        self._ramp: Ramp | None = None  # s in [0, 1] along start -> goal while a motion runs
        self._motion: str | None = None
        self._unlisten: Callable[[], None] | None = None

    # -- lifecycle -------------------------------------------------------------------------

    @classmethod
    def build_model(cls, world: SimWorld, sim: Any) -> DeviceModel:
        arm = load_arm(world, list(sim.home_pose_rad))
        return DeviceModel(joints={"arm": (arm.body, list(arm.joints))})

    def build(self, world: SimWorld) -> None:
        self.arm = load_arm(world, self.home_pose)
        self.ik = IkSolver(self.home_pose, tolerance=self.ik_tolerance)
        self._read()
        self._unlisten = self.state.listen(self._on_change)

    async def stop(self) -> None:
        if self._unlisten is not None:  # before the world goes: no JointsError from a dead arm
            self._unlisten()
            self._unlisten = None
        await super().stop()

    def unbuild(self) -> None:
        if self.ik is not None:
            self.ik.close()
            self.ik = None
        self.arm = None

    # -- control and sampling ----------------------------------------------------------------

    def joints(self) -> list[float]:
        """Measured joint positions (rad) at the last step."""
        return list(self._q)

    def tcp(self) -> list[float]:
        """Measured TCP position (m) at the last sample."""
        return list(self._tcp)

    def _read(self) -> None:
        assert self.arm is not None
        self._q, self._qd = self.arm.joint_positions()
        self._tcp = self.arm.tcp()

    def _control(self) -> None:
        arm, ramp = self.arm, self._ramp
        if arm is None or ramp is None:
            return
        ramp.advance(self.sim_clock.dt)
        s, ds = ramp.position, ramp.velocity
        q = [a + s * (b - a) for a, b in zip(self._start, self._goal, strict=True)]
        qd = [ds * (b - a) for a, b in zip(self._start, self._goal, strict=True)]
        arm.command(q, qd, self.position_gain, self.velocity_gain)
        if ramp.done:
            self._ramp = None  # the motors keep the last command: hold there

    def _deviation(self, target: Sequence[float]) -> float:
        return max(abs(a - b) for a, b in zip(self._q, target, strict=True))

    def _joints_error(self) -> float:
        target = self.state.get("MoveJoints.Joints")
        if not isinstance(target, list | tuple) or len(target) != len(self._q):
            return math.inf
        return self._deviation(target)

    def sample(self) -> None:
        """Publish joint and TCP values to the state (also at the end of every motion)."""
        if self.arm is None:
            return
        self._read()
        tcp = [round(v, 7) for v in self._tcp]
        self._publish({
            "JointPositions": [round(v, 7) for v in self._q],
            "TcpPosition": tcp,
            "TcpX": tcp[0],
            "TcpY": tcp[1],
            "TcpZ": tcp[2],
            "Moving": self._ramp is not None or max(abs(v) for v in self._qd) > 1e-3,
            "HomeError": round(self._deviation(self.home_pose), 7),
            "JointsError": round(min(self._joints_error(), 1e3), 7),
        })

    def _on_change(self, names: frozenset[str]) -> None:
        if "MoveJoints.Joints" in names:
            self.state.set("JointsError", round(min(self._joints_error(), 1e3), 7))

    # -- motion ----------------------------------------------------------------------------

    def _begin(self, goal: Sequence[float], velocity: float) -> None:
        """Start the synchronous joint move from the measured pose to ``goal``."""
        self._start = list(self._q)
        self._goal = [float(v) for v in goal]
        span = max(abs(b - a) for a, b in zip(self._start, self._goal, strict=True))
        ramp = Ramp(0.0, 1.0, 1.0)
        if span > 1e-9:
            vel = min(max(velocity, 1e-3), self.max_velocity)
            ramp = Ramp(0.0, vel / span, self.max_acceleration / span)
            ramp.move_to(1.0)
        else:
            ramp.move_to(0.0)
        self._ramp = ramp

    def _halt(self) -> None:
        """Decelerate along the path to rest (or hold where the arm is)."""
        if self._ramp is not None:
            self._ramp.stop()
        elif self.arm is not None:
            self.arm.command(list(self._q), [0.0] * len(self._q), self.position_gain, self.velocity_gain)

    async def _move(self, ctx: SkillContext, goal: Sequence[float], velocity: float,
                    settled: Callable[[], bool]) -> None:
        if self.arm is None:
            raise SkillFailure("the robot simulation is not running")
        if self._motion is not None:
            raise SkillFailure(f"the robot is busy with {self._motion}")
        for i, (v, lo, hi) in enumerate(zip(goal, self.arm.lower, self.arm.upper, strict=True)):
            if not lo <= v <= hi:
                raise SkillFailure(f"joint {i + 1} target {v:.3f} rad is outside its limits [{lo:.3f}, {hi:.3f}]")
        self._motion = ctx.skill
        done = False
        try:
            self._begin(goal, velocity)
            while self._ramp is not None:
                if ctx.held:
                    self._halt()
                    await ctx.wait_while_held()
                    self._begin(goal, velocity)
                await self.clock.sleep(self.sample_period)
            deadline = self.clock.now() + self.settle_timeout
            while True:
                self.sample()
                if settled():
                    break
                if self.clock.now() >= deadline:
                    raise SkillFailure(f"the arm did not settle within {self.settle_timeout} s "
                                       f"(joint deviation {self._deviation(goal):.5f} rad)")
                await self.clock.sleep(self.sim_clock.dt)
            done = True
        finally:
            if not done:
                self._halt()
            self._motion = None
            self.sample()

    def final_results(self, skill: str, ctx: SkillContext) -> dict[str, Any] | None:
        """Results when the postcondition came true before the motion function returned."""
        if skill == "MoveTo":
            return {"ReachedPosition": list(self.state["TcpPosition"])}
        if skill == "MoveJoints":
            return {"ReachedJoints": list(self.state["JointPositions"])}
        return None

    async def move_to(self, ctx: SkillContext) -> dict[str, Any]:
        """MoveTo(X, Y, Z, Velocity) -> ReachedPosition [x, y, z]."""
        if self.ik is None:
            raise SkillFailure("the robot simulation is not running")
        target = [float(ctx.params[k]) for k in ("X", "Y", "Z")]
        solution = await self.ik.solve_async(target, self._q)
        if solution.error > IK_ACCEPT_M:
            raise SkillFailure(f"no joint solution reaches {target} (best misses by {solution.error * 1000:.1f} mm)")

        def settled() -> bool:
            return math.dist(self._tcp, target) <= self.tcp_tolerance and max(map(abs, self._qd)) < 1e-3

        await self._move(ctx, solution.joints, float(ctx.params.get("Velocity", self.max_velocity)), settled)
        return {"ReachedPosition": list(self.state["TcpPosition"])}

    def _joint_move_settled(self, goal: Sequence[float]) -> Callable[[], bool]:
        def settled() -> bool:
            return self._deviation(goal) <= self.joint_tolerance and max(map(abs, self._qd)) < 1e-3

        return settled

    async def move_joints(self, ctx: SkillContext) -> dict[str, Any]:
        """MoveJoints(Joints[7], Velocity) -> ReachedJoints."""
        goal = [float(v) for v in ctx.params["Joints"]]
        if len(goal) != len(self._q):
            raise SkillFailure(f"Joints needs {len(self._q)} values, not {len(goal)}")
        await self._move(ctx, goal, float(ctx.params.get("Velocity", self.max_velocity)),
                         self._joint_move_settled(goal))
        return {"ReachedJoints": list(self.state["JointPositions"])}

    async def home(self, ctx: SkillContext) -> None:
        """Home: a joint move to ``sim.home_pose_rad``."""
        await self._move(ctx, self.home_pose, self.max_velocity, self._joint_move_settled(self.home_pose))


DRIVER = RobotArm
