"""Vacuum gripper driver: a suction cup, a box and two stations, simulated in pybullet.

The gripper's own world holds two station tops (static boxes, ``pick_station`` and
``place_station``, each ``[x, y, top z]``), a box (a dynamic cube of ``box_size_m`` and
``box_mass_kg``) resting on the pick station, and the suction cup (a kinematic body). Skills:

- ``Grip(X, Y, Z)``: the cup goes to ``(X, Y, Z)`` (its face; where the arm's TCP was sent) and
  the vacuum is switched on; the box is held only if the cup touches it (pybullet's closest
  points within ``contact_m``): a fixed constraint then joins them. No contact: the skill fails.
- ``Release(X, Y, Z)``: the cup carries the held box to ``(X, Y, Z)`` at ``cup_velocity_m_s``
  (the box follows through the constraint, under gravity), the vacuum goes off, and the skill
  waits until the box is at rest.

State variables follow the simulation every ``sample_period_s``: the box's position
(``BoxX``/``BoxY``/``BoxZ``), ``Holding`` (the constraint exists), ``BoxOnPick``/``BoxOnPlace``
(pybullet contact points between the box and a station top), ``Vacuum``. Conditions over these
are the skills' pre- and postconditions, so planning reads the simulation.

The cup does not follow the arm's joints: it is where the skills' parameters put it, which a
cell's task sets to the arm's target poses. ``Reset`` puts the box back on the pick station.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

from pydantic import Field

from ..model import DeviceSpec
from ..sim.models import DeviceModel
from ..sim.world import SimWorld, pb
from .base import DeviceState, SkillContext, SkillFailure
from .simulated import SimSpec, SimulatedDriver

__all__ = ["DRIVER", "GripperSim", "VacuumGripper"]

CUP_HALF = (0.02, 0.02, 0.005)
STATION_HALF = (0.1, 0.1, 0.02)
STATION_RGBA = [0.55, 0.57, 0.6, 1.0]
BOX_RGBA = [0.75, 0.5, 0.25, 1.0]
CUP_RGBA = [0.2, 0.2, 0.22, 1.0]


@dataclass(frozen=True)
class GripperBodies:
    pick_top: int
    place_top: int
    box: int
    cup: int


def _static_box(w: SimWorld, station: Sequence[float], half: Sequence[float], rgba: Sequence[float]) -> int:
    shape = w.call(pb.createCollisionShape, pb.GEOM_BOX, halfExtents=list(half))
    look = w.call(pb.createVisualShape, pb.GEOM_BOX, halfExtents=list(half), rgbaColor=list(rgba))
    return int(w.call(pb.createMultiBody, baseMass=0.0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=look,
                      basePosition=[station[0], station[1], station[2] - half[2]]))


def _on(station: Sequence[float], box_size: float) -> list[float]:
    """Where the box's centre is when it rests on ``station``."""
    return [station[0], station[1], station[2] + box_size / 2]


class GripperSim(SimSpec):
    """The ``sim:`` keys of a vacuum gripper (see the module docstring)."""

    pick_station: tuple[float, float, float] = Field(default=(0.5, -0.3, 0.25), description="x, y, top z (m)")
    place_station: tuple[float, float, float] = (0.5, 0.3, 0.25)
    box_size_m: float = Field(default=0.05, gt=0)
    box_mass_kg: float = Field(default=0.2, gt=0)
    contact_m: float = Field(default=0.003, gt=0, description="the vacuum holds when the cup is this close")
    cup_velocity_m_s: float = Field(default=0.5, gt=0)
    settle_s: float = Field(default=0.2, ge=0, description="before releasing, the carried box settles")
    sample_period_s: float = Field(default=0.02, gt=0)


class VacuumGripper(SimulatedDriver):
    """The driver behind a vacuum gripper's device file (see the module docstring)."""

    sim_spec = GripperSim
    sim: GripperSim
    model_bodies: ClassVar[Mapping[str, str]] = {"box": "the box (its centre)", "cup": "the suction cup (its centre)"}
    requires: ClassVar[Mapping[str, str]] = {
        "BoxX": "Double", "BoxY": "Double", "BoxZ": "Double", "Holding": "Boolean", "Vacuum": "Boolean",
        "BoxOnPick": "Boolean", "BoxOnPlace": "Boolean"}

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: object | None = None, *,
                 sim: Mapping[str, Any] | None = None) -> None:
        super().__init__(spec, state, clock, sim=sim)
        self.pick, self.place = list(self.sim.pick_station), list(self.sim.place_station)
        self.box_size, self.box_mass = self.sim.box_size_m, self.sim.box_mass_kg
        self.contact, self.cup_velocity = self.sim.contact_m, self.sim.cup_velocity_m_s
        self.settle_s = self.sim.settle_s
        self.world: SimWorld | None = None
        self.box = self.cup = self.pick_top = self.place_top = -1
        self.constraint: int | None = None
        self.cup_goal: list[float] | None = None

    # -- the world ---------------------------------------------------------------------------

    @staticmethod
    def build_world(w: SimWorld, sim: GripperSim) -> GripperBodies:
        """The station tops, the box on the pick station and the cup above it, in ``w``."""
        pick_top = _static_box(w, sim.pick_station, STATION_HALF, STATION_RGBA)
        place_top = _static_box(w, sim.place_station, STATION_HALF, STATION_RGBA)
        half = sim.box_size_m / 2
        shape = w.call(pb.createCollisionShape, pb.GEOM_BOX, halfExtents=[half] * 3)
        look = w.call(pb.createVisualShape, pb.GEOM_BOX, halfExtents=[half] * 3, rgbaColor=BOX_RGBA)
        box = w.call(pb.createMultiBody, baseMass=sim.box_mass_kg, baseCollisionShapeIndex=shape,
                     baseVisualShapeIndex=look, basePosition=_on(sim.pick_station, sim.box_size_m))
        w.call(pb.changeDynamics, box, -1, lateralFriction=0.8)
        cup_shape = w.call(pb.createCollisionShape, pb.GEOM_BOX, halfExtents=list(CUP_HALF))
        cup_look = w.call(pb.createVisualShape, pb.GEOM_BOX, halfExtents=list(CUP_HALF), rgbaColor=CUP_RGBA)
        pick = sim.pick_station
        cup = w.call(pb.createMultiBody, baseMass=0.0, baseCollisionShapeIndex=cup_shape,
                     baseVisualShapeIndex=cup_look, basePosition=[pick[0], pick[1], pick[2] + 0.3])
        return GripperBodies(int(pick_top), int(place_top), int(box), int(cup))

    @classmethod
    def build_model(cls, world: SimWorld, sim: Any) -> DeviceModel:
        bodies = cls.build_world(world, sim)
        return DeviceModel(bodies={"box": bodies.box, "cup": bodies.cup})

    def build(self, world: SimWorld) -> None:
        self.world = world
        built = self.build_world(world, self.sim)
        self.pick_top, self.place_top, self.box, self.cup = built.pick_top, built.place_top, built.box, built.cup

    def unbuild(self) -> None:
        self.world = None

    def _on(self, station: Sequence[float]) -> list[float]:
        return _on(station, self.box_size)

    def _cup_face(self) -> list[float]:
        assert self.world is not None
        pos, _ = self.world.call(pb.getBasePositionAndOrientation, self.cup)
        return [pos[0], pos[1], pos[2] - CUP_HALF[2]]

    def _place_cup(self, face: Sequence[float]) -> None:
        assert self.world is not None
        self.world.call(pb.resetBasePositionAndOrientation, self.cup, [face[0], face[1], face[2] + CUP_HALF[2]],
                        [0, 0, 0, 1])

    def _control(self) -> None:
        """Move the cup toward its goal at the cup velocity (the held box follows)."""
        if self.world is None or self.cup_goal is None:
            return
        face = self._cup_face()
        step = self.cup_velocity * self.sim_clock.dt
        delta = [g - f for g, f in zip(self.cup_goal, face, strict=True)]
        dist = sum(d * d for d in delta) ** 0.5
        if dist <= step:
            self._place_cup(self.cup_goal)
            self.cup_goal = None
        else:
            self._place_cup([f + d * step / dist for f, d in zip(face, delta, strict=True)])

    def _touching(self, a: int, b: int, within: float) -> bool:
        assert self.world is not None
        return bool(self.world.call(pb.getClosestPoints, a, b, within))

    def _box_speed(self) -> float:
        assert self.world is not None
        lin, _ang = self.world.call(pb.getBaseVelocity, self.box)
        return float(sum(v * v for v in lin) ** 0.5)

    def sample(self) -> None:
        if self.world is None:
            return
        pos, _ = self.world.call(pb.getBasePositionAndOrientation, self.box)
        values = {
            "BoxX": round(pos[0], 5), "BoxY": round(pos[1], 5), "BoxZ": round(pos[2], 5),
            "Holding": self.constraint is not None,
            "BoxOnPick": self._touching(self.box, self.pick_top, 0.001),
            "BoxOnPlace": self._touching(self.box, self.place_top, 0.001),
        }
        self._publish(values)

    # -- skills ------------------------------------------------------------------------------

    async def _go(self, ctx: SkillContext, face: Sequence[float]) -> None:
        self.cup_goal = list(face)
        try:
            while self.cup_goal is not None:
                await ctx.sleep(self.sample_period)
        finally:
            self.cup_goal = None

    async def grip(self, ctx: SkillContext) -> dict[str, Any]:
        """Grip(X, Y, Z): cup to the point, vacuum on, hold the box if the cup touches it."""
        if self.world is None:
            raise SkillFailure("the gripper simulation is not running")
        target = [float(ctx.params["X"]), float(ctx.params["Y"]), float(ctx.params["Z"])]
        await self._go(ctx, target)
        self.state.set("Vacuum", True)
        if not self._touching(self.cup, self.box, self.contact):
            self.state.set("Vacuum", False)
            raise SkillFailure(f"no box under the cup at ({target[0]:.3f}, {target[1]:.3f}, {target[2]:.3f})")
        cup_face, box_pos = self._cup_face(), self.world.call(pb.getBasePositionAndOrientation, self.box)[0]
        offset = [b - c for b, c in zip(box_pos, cup_face, strict=True)]
        offset[2] -= CUP_HALF[2]
        self.constraint = self.world.call(pb.createConstraint, self.cup, -1, self.box, -1, pb.JOINT_FIXED,
                                          [0, 0, 0], offset, [0, 0, 0])
        await ctx.sleep(self.sample_period * 2)
        self.sample()
        return {"Held": True}

    async def release(self, ctx: SkillContext) -> dict[str, Any]:
        """Release(X, Y, Z): carry the held box there, vacuum off, wait until the box rests."""
        if self.world is None or self.constraint is None:
            raise SkillFailure("no box is held")
        await self._go(ctx, [float(ctx.params["X"]), float(ctx.params["Y"]), float(ctx.params["Z"])])
        await ctx.sleep(self.settle_s)  # the box, trailing the cup, comes to rest under it
        self.world.call(pb.removeConstraint, self.constraint)
        self.constraint = None
        self.state.set("Vacuum", False)
        self._place_cup([*self._cup_face()[:2], self._cup_face()[2] + 0.05])  # the cup lifts off
        for _ in range(200):
            await ctx.sleep(self.sample_period)
            if self._box_speed() < 1e-3:
                break
        self.sample()
        return {"BoxPosition": [self.state["BoxX"], self.state["BoxY"], self.state["BoxZ"]]}

    async def reset_box(self) -> None:
        """Device method ``ResetBox``: vacuum off, the box back on the pick station."""
        if self.world is None:
            return
        if self.constraint is not None:
            self.world.call(pb.removeConstraint, self.constraint)
            self.constraint = None
        self.state.set("Vacuum", False)
        self.world.call(pb.resetBasePositionAndOrientation, self.box, self._on(self.pick), [0, 0, 0, 1])
        self.world.call(pb.resetBaseVelocity, self.box, [0, 0, 0], [0, 0, 0])
        self.sample()


DRIVER = VacuumGripper
