"""An in-memory world for planning without OPC UA: the planner's test double.

:class:`SimWorld` holds predicate truth values and is a :class:`BTFactory`: its conditions read
the world, its skill leaves (:class:`SimSkill`) run for ``ticks`` ticks, then make their
postconditions true (plus any extra ``sets``), write their ``results`` to their provided ports
and record the consumed parameters they were started with::

    world = SimWorld({"axis.powered": True})
    world.behave("HMI.GetAxisPosition", ticks=2, results={"Position": 0.4})
    world.behave("Axis.Reset", fails=True)
    root = Planner(library, world, ["axis.at_target"]).build()

``world.log`` lists "start K", "done K", "fail K", "halt K" in order; ``starts``, ``halts``,
``completions`` and ``condition_ticks`` count per key / predicate; ``params[(key, name)]`` is
the last value a skill was started with.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from opcua_skills.bt import Action, BlackboardError, InputPort, Node, OutputPort, Status
from opcua_skills.bt.core import FAILURE, RUNNING, SUCCESS

from .nodes import PredicateCondition
from .skills import SkillDescription

__all__ = ["Behaviour", "SimCondition", "SimSkill", "SimWorld", "paper_library", "tick_table"]

Value = Any | Callable[["SimWorld"], Any]


@dataclass
class Behaviour:
    """How a simulated skill behaves.

    ``ticks``: RUNNING for this many ticks, completing on the next one (0: completes in its
    first tick). ``fails``: complete with FAILURE instead (a bool or ``fn(world)``).
    ``achieves``: on success set the postconditions true. ``sets``: further predicates set on
    success (e.g. ``{"axis.no_error": False}`` to undo something); ``on_start``: predicates set
    when it starts. ``results``: result name -> value (or ``fn(world)``) for provided ports.
    ``halt_ticks``: a halt is confirmed on the n-th poll (the engine polls in the tick of the
    halt and in every tick after; 0: immediate).
    """

    ticks: int = 1
    fails: bool | Callable[[SimWorld], bool] = False
    achieves: bool = True
    sets: Mapping[str, bool] = field(default_factory=dict)
    on_start: Mapping[str, bool] = field(default_factory=dict)
    results: Mapping[str, Value] = field(default_factory=dict)
    halt_ticks: int = 0
    reason: str = ""


class SimCondition(PredicateCondition):
    """A PredicateCondition over a SimWorld that counts its ticks in ``world.condition_ticks``."""

    def __init__(self, world: SimWorld, predicate: str) -> None:
        super().__init__(predicate, world.state)
        self.world = world

    def check(self) -> bool:
        self.world.condition_ticks[self.predicate] += 1
        return bool(self.state.get(self.predicate, False))


class SimSkill(Action):
    """F_skill of a description in a SimWorld (one subclass per key carries its ports)."""

    desc: SkillDescription
    world: SimWorld

    def __init__(self, world: SimWorld, desc: SkillDescription) -> None:
        super().__init__(desc.key, remap=desc.remap)
        self.world = world
        self.desc = desc
        self._left = 0
        self._halt_left = 0

    @property
    def behaviour(self) -> Behaviour:
        return self.world.behaviours.get(self.desc.key) or Behaviour()

    def on_start(self) -> Status:
        w, key = self.world, self.desc.key
        w.starts[key] += 1
        w.log.append(f"start {key}")
        for p in self.desc.consumes:
            try:
                w.params[(key, p)] = self.get_input(p)
            except BlackboardError:
                w.params.pop((key, p), None)  # no value: the device keeps its parameter
        b = self.behaviour
        w.state.update(b.on_start)
        self._left = b.ticks
        return self._step(b)

    def on_running(self) -> Status:
        return self._step(self.behaviour)

    def _step(self, b: Behaviour) -> Status:
        w, key = self.world, self.desc.key
        if self._left > 0:
            self._left -= 1
            return RUNNING
        fails = b.fails(w) if callable(b.fails) else b.fails
        if fails:
            w.log.append(f"fail {key}")
            self.failure_reason = b.reason or f"{key} failed"
            return FAILURE
        if b.achieves:
            for p in self.desc.post:
                w.state[p] = True
        w.state.update(b.sets)
        for r in self.desc.provides:
            if r in b.results:
                v = b.results[r]
                self.set_output(r, v(w) if callable(v) else v)
        w.completions[key] += 1
        w.log.append(f"done {key}")
        return SUCCESS

    def on_halted(self) -> bool | None:
        w, key = self.world, self.desc.key
        w.halts[key] += 1
        w.log.append(f"halt {key}")
        self._halt_left = self.behaviour.halt_ticks
        return self._halt_left <= 0

    def halt_pending(self) -> bool:
        self._halt_left -= 1
        if self._halt_left <= 0:
            self.world.log.append(f"halted {self.desc.key}")
            return False
        return True


class SimWorld:
    """Predicate truth values plus a BTFactory whose leaves act on them (module docstring)."""

    def __init__(self, state: Mapping[str, bool] | None = None) -> None:
        self.state: dict[str, bool] = dict(state or {})
        self.behaviours: dict[str, Behaviour] = {}
        self.log: list[str] = []
        self.params: dict[tuple[str, str], Any] = {}
        self.starts: Counter[str] = Counter()
        self.halts: Counter[str] = Counter()
        self.completions: Counter[str] = Counter()
        self.condition_ticks: Counter[str] = Counter()
        self._types: dict[tuple[str, tuple[str, ...], tuple[str, ...]], type[SimSkill]] = {}

    def behave(self, key: str, **kw: Any) -> Behaviour:
        """Set the Behaviour of skill ``key`` (keyword arguments of :class:`Behaviour`)."""
        b = Behaviour(**kw)
        self.behaviours[key] = b
        return b

    def __getitem__(self, predicate: str) -> bool:
        return self.state.get(predicate, False)

    def __setitem__(self, predicate: str, value: bool) -> None:
        self.state[predicate] = bool(value)

    def set(self, **values: bool) -> None:
        """``world.set(**{"axis.powered": True})``."""
        self.state.update(values)

    # -- BTFactory -------------------------------------------------------------------------
    def skill_leaf(self, desc: SkillDescription) -> Node:
        sig = (desc.key, tuple(desc.consumes), tuple(desc.provides))
        cls = self._types.get(sig)
        if cls is None:
            ports = tuple(InputPort(p) for p in desc.consumes) + tuple(OutputPort(r) for r in desc.provides)
            cls = type(f"Sim[{desc.key}]", (SimSkill,), {"ports": ports})
            self._types[sig] = cls
        return cls(self, desc)

    def condition(self, predicate: str) -> Node:
        return SimCondition(self, predicate)


def paper_library() -> list[SkillDescription]:
    """The paper's module as descriptions (predicates as in ``opcua_skills/devices/*.yaml``):
    Safety.Acknowledge, Axis.MoveAbsolute/Reset/PowerOn, HMI.GetAxisPosition (its result
    Position reaches MoveAbsolute's Target through the blackboard key ``axis_target``) and
    Robot.MoveTo."""
    return [
        SkillDescription("Safety", "Acknowledge", pre=("safety.estop_released",), post=("safety.ok",)),
        SkillDescription(
            "Axis",
            "MoveAbsolute",
            pre=("axis.target_set",),
            inv=("axis.no_error", "axis.powered"),
            post=("axis.at_target",),
            consumes={"Target": "axis_target"},
        ),
        SkillDescription("Axis", "Reset", post=("axis.no_error",)),
        SkillDescription("Axis", "PowerOn", pre=("axis.no_error",), post=("axis.powered",)),
        SkillDescription("HMI", "GetAxisPosition", post=("axis.target_set",), provides={"Position": "axis_target"}),
        SkillDescription("Robot", "MoveTo", pre=("robot.reachable",), post=("robot.at_target",)),
    ]


def tick_table(
    root: Node,
    world: SimWorld,
    ticks: int,
    before: Callable[[int], None] | None = None,
    until_done: bool = False,
) -> list[str]:
    """Tick ``root`` up to ``ticks`` times; row i is ``"<status letter> | <world events of tick
    i+1, comma-separated>"`` (``before(i)`` runs before tick i+1). ``until_done`` stops after
    the first SUCCESS/FAILURE."""
    rows = []
    for i in range(ticks):
        if before is not None:
            before(i)
        n = len(world.log)
        s = root.tick()
        events = ", ".join(world.log[n:])
        rows.append(f"{s.value[0]} | {events}".rstrip())
        if until_done and s is not RUNNING:
            break
    return rows
