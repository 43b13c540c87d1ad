"""The driver contract: the Python code behind a device's skills and state.

A driver subclasses ``Driver`` and implements one coroutine per skill, named after the skill in
snake_case (``MoveAbsolute`` -> ``move_absolute``) or after ``SkillSpec.function``::

    async def move_absolute(self, ctx: SkillContext) -> dict[str, Any] | None:
        ...                      # ctx.params holds the latched parameters
        await ctx.sleep(0.1)     # simulated time; pauses while the skill is held
        return {"ReachedPosition": self.state["Position"]}   # FinalResultData

Returning means the function is done (SUCCESS); raising ``SkillFailure`` means FAILURE with its
reason; being cancelled means the skill is halted: stop the motion in a ``finally``. The server
runs the function as F_skill inside the skill's own ``Skill_BT`` and evaluates the conditions.
Device methods (``DeviceSpec.methods``) map the same way to plain coroutines taking keyword
arguments; raising ``MethodRefused`` returns its status code to the caller.
"""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable, Iterable, Mapping
from typing import Any, ClassVar, Protocol

from pydantic import BaseModel

from ..bt.clock import Clock, WallClock
from ..model import DeviceSpec, import_driver, snake_case

__all__ = [
    "DeviceState",
    "Driver",
    "MethodRefused",
    "SkillContext",
    "SkillClock",
    "SkillFailure",
    "WallClock",
    "driver_problems",
    "load_driver",
]


class SkillClock(Clock, Protocol):
    """Time as skills see it: the engine's clock (seconds from ``now()``) that can also ``sleep``."""

    async def sleep(self, seconds: float) -> None: ...


class SkillFailure(Exception):
    """Raised by a skill function: the skill fails with this reason (FailureReason)."""


class MethodRefused(Exception):
    """Raised by a device method: the call returns ``status`` (an asyncua StatusCodes name)."""

    def __init__(self, reason: str, status: str = "BadInvalidState") -> None:
        self.reason = reason
        self.status = status
        super().__init__(reason)


Listener = Callable[[frozenset[str]], None]


class DeviceState:
    """The device's values: state variables by name and skill parameters as ``Skill.Param``.

    ``update`` checks state variables against their specs (a driver's wrong value fails
    loudly) unless ``checked`` says the caller already did (a write from the wire, checked by
    ``codec.check_variant``); parameters arrive checked at Start (``SkillRuntime``) and are
    stored as they are. Listeners hear the names that changed; conditions are evaluated against
    ``values`` directly.
    """

    def __init__(self, spec: DeviceSpec) -> None:
        self.spec = spec
        self.values: dict[str, Any] = {n: v.initial for n, v in spec.state.items()}
        for sname, skill in spec.skills.items():
            for pname, p in skill.parameters.items():
                self.values[f"{sname}.{pname}"] = p.default
        self._listeners: list[Listener] = []

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    def get(self, name: str, default: Any = None) -> Any:
        return self.values.get(name, default)

    def set(self, name: str, value: Any, *, checked: bool = False) -> None:
        self.update({name: value}, checked=checked)

    def update(self, changes: Mapping[str, Any], *, checked: bool = False) -> None:
        """Set several values at once; listeners hear once, with the names that changed."""
        changed = []
        for name, value in changes.items():
            var = self.spec.state.get(name)
            if var is not None and not checked:
                value = var.check(value, name)
            elif name not in self.values:
                raise KeyError(f"{self.spec.device} has no state variable {name!r}")
            if self.values[name] != value:
                self.values[name] = value
                changed.append(name)
        if changed:
            names = frozenset(changed)
            for listener in list(self._listeners):
                listener(names)

    def listen(self, listener: Listener) -> Callable[[], None]:
        """Call ``listener(names)`` after every change; returns a function that removes it."""
        self._listeners.append(listener)
        return lambda: self._listeners.remove(listener) if listener in self._listeners else None


class SkillContext:
    """What a running skill function sees: its latched parameters, the state, the clock."""

    def __init__(self, skill: str, params: Mapping[str, Any], state: DeviceState, clock: SkillClock) -> None:
        self.skill = skill
        self.params = dict(params)
        self.state = state
        self.clock = clock
        self._running = asyncio.Event()
        self._running.set()

    @property
    def held(self) -> bool:
        return not self._running.is_set()

    def hold(self) -> None:
        self._running.clear()

    def unhold(self) -> None:
        self._running.set()

    async def wait_while_held(self) -> None:
        await self._running.wait()

    async def sleep(self, seconds: float) -> None:
        """Sleep ``seconds`` of clock time, not counting time spent held."""
        await self._running.wait()
        await self.clock.sleep(seconds)
        await self._running.wait()


SkillFunction = Callable[[SkillContext], Awaitable[Mapping[str, Any] | None]]


class Driver:
    """Base class of device behaviour. Subclasses add one coroutine per skill (see module doc).

    ``sim_spec``: the model of the device file's ``sim:`` block (``SimulatedDriver``'s);
    None for a driver that takes no ``sim:`` keys."""

    sim_spec: ClassVar[type[BaseModel] | None] = None

    requires: ClassVar[Mapping[str, str]] = {}
    """State variables the driver reads and writes: name -> type (checked before serving)."""

    def __init__(self, spec: DeviceSpec, state: DeviceState, clock: SkillClock | None = None) -> None:
        self.spec = spec
        self.state = state
        self.clock: SkillClock = clock or WallClock()
        self.options: dict[str, Any] = dict(spec.options)

    async def start(self) -> None:
        """Called once when the device server starts (begin simulation, sampling)."""

    async def stop(self) -> None:
        """Called once when the device server stops; release everything."""

    def final_results(self, skill: str, ctx: SkillContext) -> Mapping[str, Any] | None:
        """Results of a skill whose function was halted because its postcondition came true.

        The skill succeeds then (the Fallback in Skill_BT) without the function's return value;
        override to report results from the state (e.g. the position reached).
        """
        return None

    def skill_function(self, skill: str) -> SkillFunction:
        name = self.spec.skills[skill].function or snake_case(skill)
        fn = getattr(self, name, None)
        if fn is None or not callable(fn):
            raise AttributeError(f"driver {type(self).__name__} has no function {name!r} for skill {skill}")
        return fn  # type: ignore[no-any-return]

    def method_function(self, method: str) -> Callable[..., Awaitable[Any]]:
        name = self.spec.methods[method].function or snake_case(method)
        fn = getattr(self, name, None)
        if fn is None or not callable(fn):
            raise AttributeError(f"driver {type(self).__name__} has no function {name!r} for method {method}")
        return fn  # type: ignore[no-any-return]

    def missing_functions(self) -> Iterable[str]:
        """Skills and methods of the spec that this driver cannot run (checked before serving)."""
        for skill in self.spec.skills:
            try:
                self.skill_function(skill)
            except AttributeError as exc:
                yield str(exc)
        for method in self.spec.methods:
            try:
                self.method_function(method)
            except AttributeError as exc:
                yield str(exc)

    @classmethod
    def spec_problems(cls, spec: DeviceSpec) -> list[str]:
        """What ``spec`` lacks for this driver, without running it: state variables of
        ``requires``, and the functions of its skills and methods."""
        out = []
        for name, type_name in cls.requires.items():
            var = spec.state.get(name)
            if var is None:
                out.append(f"driver {spec.driver} needs the state variable {name} ({type_name})")
            elif var.type != type_name:
                out.append(f"driver {spec.driver} needs state.{name} of type {type_name}, not {var.type}")
        for kind, items in (("skill", spec.skills), ("method", spec.methods)):
            for item, item_spec in items.items():
                fn = item_spec.function or snake_case(item)
                if not callable(getattr(cls, fn, None)):
                    out.append(f"driver {spec.driver} has no function {fn!r} for {kind} {item}")
        return out


def driver_problems(spec: DeviceSpec) -> list[str]:
    """Why a server could not serve ``spec`` with its driver (empty: it can)."""
    try:
        cls = load_driver(spec.driver)
    except ValueError as exc:
        return [str(exc)]
    return cls.spec_problems(spec)


def load_driver(name: str) -> type[Driver]:
    """``linear_axis`` -> ``opcua_skills.drivers.linear_axis.DRIVER``; ``pkg.mod:Class`` for your own."""
    cls = import_driver(name)
    if not (isinstance(cls, type) and issubclass(cls, Driver)):
        raise ValueError(f"driver {name!r} defines no Driver subclass {name.partition(':')[2] or 'DRIVER'}")
    return cls
