"""Linear axis driver: a prismatic joint in pybullet with a power stage and drive faults.

Skills (``devices/axis.yaml``): ``MoveAbsolute(Target, Velocity)``, ``Home``, ``PowerOn``,
``PowerOff``, ``Reset``. Device methods: ``Block(Blocked)`` jams the carriage with two static
obstacles, ``InjectFault()`` trips a drive fault. For tests: ``fault()``, ``set_blocked()``,
``measured()``.

Control: every simulation step a set-point generator (``Ramp``: velocity and acceleration
limited) advances the commanded position, and the joint is velocity-controlled with
``feed-forward + gain * (commanded - measured)``, clamped to the move's velocity, which is at
most ``sim.max_velocity_m_s`` - so the carriage never exceeds its velocity limit. Powered off,
a brake holds the carriage. When ``|commanded - measured|`` exceeds ``sim.following_error_m``
(a jammed carriage), the axis reports ``Error``/``ErrorCode 1``, stops commanding motion and the
running skill fails. ``fault()`` (``ErrorCode 2``) also cuts the power: ``Reset`` then
``PowerOn`` recover.

Clock: ``LinearAxis(spec, state, clock)`` uses ``clock`` if it is a ``SimClock`` (shared, e.g. an
accelerated one in tests) and otherwise its own ``SimClock`` from the device file's ``sim:``
block (``speed``, ``dt``), so a device file alone gives a working device. The clock it runs on is
``driver.clock``: servers must give skills and timeouts that clock. ``sim=`` overrides
``spec.sim`` keys. ``start()`` builds the world and acquires the clock; ``stop()`` disconnects.
Halting a skill is cancelling its task: the carriage decelerates to rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

from pydantic import Field

from ..contract import is_unset
from ..model import DeviceSpec
from ..sim.models import AxisModel, DeviceModel, build_linear_axis
from ..sim.profile import Ramp
from ..sim.world import SimWorld
from .base import DeviceState, MethodRefused, SkillContext, SkillFailure
from .simulated import SimSpec, SimulatedDriver

__all__ = ["DRIVER", "DRIVE_FAULT", "FOLLOWING_ERROR", "AxisSim", "LinearAxis"]

FOLLOWING_ERROR = 1
DRIVE_FAULT = 2


class AxisSim(SimSpec):
    """The ``sim:`` block of a linear axis (``devices/axis.yaml`` explains each key)."""

    stroke_m: float = Field(default=1.0, gt=0)
    max_velocity_m_s: float = Field(default=0.5, gt=0)
    max_acceleration_m_s2: float = Field(default=2.0, gt=0)
    max_force_n: float = Field(default=200.0, gt=0)
    brake_force_n: float | None = Field(default=None, gt=0, description="default: max_force_n")
    carriage_mass_kg: float = Field(default=5.0, gt=0)
    position_gain_1_s: float = Field(default=20.0, ge=0)
    following_error_m: float = Field(default=0.01, gt=0)
    in_position_m: float = Field(default=0.0002, gt=0)
    homing_velocity_m_s: float = Field(default=0.1, gt=0)
    power_on_s: float = Field(default=0.2, ge=0)
    reset_s: float = Field(default=0.1, ge=0)
    initial_position_m: float = 0.0


class LinearAxis(SimulatedDriver):
    """The driver behind ``devices/axis.yaml`` (see the module docstring)."""

    sim_spec = AxisSim
    sim: AxisSim
    model_joints: ClassVar[Mapping[str, str]] = {"slide": "the carriage's prismatic joint (m from 0)"}
    requires: ClassVar[Mapping[str, str]] = {"Position": "Double", "Velocity": "Double", "Command": "Double", "PoweredOn": "Boolean", "Homed": "Boolean",
                "Moving": "Boolean", "Blocked": "Boolean", "Error": "Boolean", "ErrorCode": "UInt32", "ErrorText": "String"}

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: object | None = None, *,
                 sim: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, state, clock, sim=sim)
        opts = self.sim
        self.stroke = opts.stroke_m
        self.max_velocity = opts.max_velocity_m_s
        self.max_acceleration = opts.max_acceleration_m_s2
        self.max_force = opts.max_force_n
        self.brake_force = opts.brake_force_n if opts.brake_force_n is not None else self.max_force
        self.mass = opts.carriage_mass_kg
        self.gain = opts.position_gain_1_s
        self.following_limit = opts.following_error_m
        self.in_position = opts.in_position_m
        self.homing_velocity = opts.homing_velocity_m_s
        self.power_on_s = opts.power_on_s
        self.reset_s = opts.reset_s
        self.initial_position = opts.initial_position_m
        self.ramp = Ramp(self.initial_position, self.max_velocity, self.max_acceleration)
        self.model: AxisModel | None = None
        self._velocity_limit = self.max_velocity
        self._measured = (self.initial_position, 0.0)
        self._motion: str | None = None  # the skill that owns the set-point generator

    # -- lifecycle -------------------------------------------------------------------------

    @staticmethod
    def build_axis(world: SimWorld, sim: AxisSim) -> AxisModel:
        """The rail and carriage of ``sim`` in ``world``."""
        return build_linear_axis(world, sim.stroke_m, sim.max_force_n, sim.max_velocity_m_s, sim.carriage_mass_kg,
                                 position=sim.initial_position_m)

    @classmethod
    def build_model(cls, world: SimWorld, sim: Any) -> DeviceModel:
        axis = cls.build_axis(world, sim)
        return DeviceModel(joints={"slide": (axis.body, [axis.joint])})

    def build(self, world: SimWorld) -> None:
        self.model = self.build_axis(world, self.sim)
        self.ramp.reset(self.initial_position)

    def unbuild(self) -> None:
        self.model = None

    # -- the control law and the sampler (every step / every sample period) ----------------

    def measured(self) -> tuple[float, float]:
        """The carriage's measured (position m, velocity m/s) at the last step."""
        return self._measured

    def _control(self) -> None:
        model = self.model
        if model is None:
            return
        p, v = self._measured = model.position()
        if not self.state["PoweredOn"]:
            self.ramp.reset(p)
            model.drive(0.0, self.brake_force)
            return
        self.ramp.advance(self.sim_clock.dt)
        error = self.ramp.position - p
        if abs(error) > self.following_limit:
            self.trip(FOLLOWING_ERROR, f"following error: {abs(error) * 1000:.1f} mm between commanded "
                      f"{self.ramp.position:.4f} m and measured {p:.4f} m (blocked?)", power_off=False)
            model.drive(0.0, self.max_force)
            return
        limit = self._velocity_limit
        model.drive(max(-limit, min(limit, self.ramp.velocity + self.gain * error)), self.max_force)

    def sample(self) -> None:
        """Publish the measured values to the state (also called at the end of every motion)."""
        p, v = self._measured
        self._publish({
            "Position": round(p, 7),
            "Velocity": round(v, 7),
            "Command": round(self.ramp.position, 7),
            "Moving": abs(v) >= 1e-3 or not self.ramp.done,
        })

    # -- faults (Python API and device methods) ----------------------------------------------

    def trip(self, code: int, text: str, power_off: bool) -> None:
        """Enter the error state: motion stops where the carriage is; maybe cut the power."""
        self.ramp.reset(self._measured[0])
        changes: dict[str, Any] = {"Error": True, "ErrorCode": code, "ErrorText": text}
        if power_off:
            changes["PoweredOn"] = False
        self.state.update(changes)

    def fault(self, text: str = "drive fault (injected)") -> None:
        """Inject a drive fault: Error, ErrorCode 2, power off."""
        self.trip(DRIVE_FAULT, text, power_off=True)

    def set_blocked(self, blocked: bool) -> None:
        """Jam the carriage where it stands (obstacles 5 mm either side), or free it."""
        if self.model is None:
            raise MethodRefused("the axis simulation is not running", "BadInvalidState")
        if blocked:
            self.model.block()
        else:
            self.model.unblock()
        self.state.set("Blocked", bool(blocked))

    async def block(self, Blocked: bool) -> None:  # noqa: N803 - the OPC UA input name
        """Device method ``Block(Blocked)``."""
        self.set_blocked(Blocked)

    async def inject_fault(self) -> None:
        """Device method ``InjectFault()``."""
        self.fault()

    # -- skills ----------------------------------------------------------------------------

    def _check_ready(self) -> None:
        if self.state["Error"]:
            raise SkillFailure(f"axis error {self.state['ErrorCode']}: {self.state['ErrorText']}")
        if not self.state["PoweredOn"]:
            raise SkillFailure("axis is not powered")
        if self.model is None:
            raise SkillFailure("the axis simulation is not running")

    async def _move(self, ctx: SkillContext, target: float, velocity: float) -> None:
        """Move to ``target``; fails on error or power loss; a cancel or failure decelerates."""
        if self._motion is not None:
            raise SkillFailure(f"the axis is busy with {self._motion}")
        if not 0.0 <= target <= self.stroke:
            raise SkillFailure(f"target {target} m is outside the stroke 0..{self.stroke} m")
        self._check_ready()
        velocity = min(max(velocity, 1e-3), self.max_velocity)
        self._motion = ctx.skill
        reached = False
        try:
            self._velocity_limit = velocity
            self.ramp.move_to(target, velocity)
            while True:
                if ctx.held:
                    self.ramp.stop()
                    await ctx.wait_while_held()
                    self._check_ready()
                    self.ramp.move_to(target, velocity)
                self._check_ready()
                p, v = self._measured
                if self.ramp.done and abs(p - target) <= self.in_position and abs(v) < 1e-3:
                    reached = True
                    break
                await self.clock.sleep(self.sample_period)
        finally:
            if not reached and not self.state["Error"]:
                self.ramp.stop()
            self._velocity_limit = self.max_velocity
            self._motion = None
            self.sample()

    def final_results(self, skill: str, ctx: SkillContext) -> dict[str, Any] | None:
        """Results when the postcondition came true before the motion function returned."""
        if skill in ("MoveAbsolute", "Home"):
            return {"ReachedPosition": self.state["Position"]}
        return None

    async def move_absolute(self, ctx: SkillContext) -> dict[str, Any]:
        """MoveAbsolute(Target, Velocity) -> ReachedPosition."""
        spec = self.spec.skills[ctx.skill].parameters.get("Target")
        target = ctx.params.get("Target")
        if spec is None or target is None or is_unset(spec, target):
            raise SkillFailure("no target position set")
        await self._move(ctx, float(target), float(ctx.params.get("Velocity", self.max_velocity)))
        return {"ReachedPosition": self.state["Position"]}

    async def home(self, ctx: SkillContext) -> dict[str, Any]:
        """Home: move to 0 at the homing velocity, then Homed."""
        await self._move(ctx, 0.0, self.homing_velocity)
        self.state.set("Homed", True)
        return {"ReachedPosition": self.state["Position"]}

    async def power_on(self, ctx: SkillContext) -> None:
        if self.state["PoweredOn"]:
            return
        if self.state["Error"]:
            raise SkillFailure(f"cannot power on with error {self.state['ErrorCode']} (Reset first)")
        await ctx.sleep(self.power_on_s)
        if self.state["Error"]:
            raise SkillFailure(f"error during power-on: {self.state['ErrorText']}")
        self.ramp.reset(self._measured[0])
        self.state.set("PoweredOn", True)

    async def power_off(self, ctx: SkillContext) -> None:
        """Decelerate any motion to rest, then switch off (the brake holds)."""
        self.ramp.stop()
        while not self.ramp.done and self.state["PoweredOn"]:
            await ctx.sleep(self.sample_period)
        self.state.set("PoweredOn", False)

    async def reset(self, ctx: SkillContext) -> None:
        """Clear the error (the cause may persist: a jammed axis errs again when it moves)."""
        await ctx.sleep(self.reset_s)
        self.ramp.reset(self._measured[0])
        self._publish({"Error": False, "ErrorCode": 0, "ErrorText": ""})


DRIVER = LinearAxis
