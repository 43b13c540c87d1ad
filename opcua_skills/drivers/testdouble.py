"""A driver for tests and examples: skills of configurable duration and outcome, no physics.

Every skill of the device file runs the same generic function, configured per skill under
``options.skills.<Skill>`` of the device file::

    options:
      skills:
        Move:  {duration: 0.2, set: {Position: "$Target"}, results: {Reached: "$Target"}}
        Break: {outcome: failure, reason: "gripper jammed"}
        Hang:  {duration: 3600, ignore_halt: true}

``duration`` (seconds of the driver's clock) is overridden by a ``Duration`` parameter when the
skill has one; ``set`` writes state variables when the skill finishes; ``results`` gives the
FinalResultData (``$Name`` reads a parameter or a state variable); ``outcome: failure`` fails
with ``reason``; ``ignore_halt`` keeps running for ``halt_delay`` seconds after a halt (a skill
that is slow to stop). Each finished run increments the state variable ``Counter`` if the device
has one. Device methods: ``SetError(Error)`` sets the ``Error`` variable (the fault, or its
clearing by a test), ``Reset()`` clears it (a person's reset after a fault: the alarm that
``Error`` raised clears); every call is recorded with its arguments in ``calls``.
"""

from __future__ import annotations

import asyncio
from collections.abc import Mapping
from typing import Any

from ..model import DeviceSpec
from .base import Driver, SkillContext, SkillFailure, SkillFunction

__all__ = ["DRIVER", "TestDoubleDriver"]


class TestDoubleDriver(Driver):
    """Generic skills driven by the device file's ``options``; see the module docstring."""

    __test__ = False  # not a pytest class

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.runs: dict[str, int] = {}
        self.calls: list[tuple[str, dict[str, Any]]] = []

    @classmethod
    def spec_problems(cls, spec: DeviceSpec) -> list[str]:
        """Every skill and method runs; ``options.skills`` must name skills, ``set`` state variables."""
        out = []
        for skill, cfg in dict(spec.options.get("skills") or {}).items():
            if skill not in spec.skills:
                out.append(f"options.skills.{skill}: no skill {skill} in this file")
                continue
            for name in dict((cfg or {}).get("set") or {}):
                if name not in spec.state:
                    out.append(f"options.skills.{skill}.set: no state variable {name}")
        return out

    def skill_function(self, skill: str) -> SkillFunction:
        if skill not in self.spec.skills:
            raise AttributeError(f"no skill {skill!r}")

        async def run(ctx: SkillContext) -> Mapping[str, Any] | None:
            return await self._run(skill, ctx)

        return run

    def method_function(self, method: str) -> Any:
        if method not in self.spec.methods:
            raise AttributeError(f"no method {method!r}")

        async def call(**kwargs: Any) -> None:
            self.calls.append((method, kwargs))
            if method == "SetError" and "Error" in self.state.values:
                self.state.set("Error", bool(kwargs.get("Error", True)))
            elif method == "Reset" and "Error" in self.state.values:
                self.state.set("Error", False)

        return call

    def set_error(self, error: bool = True) -> None:
        self.state.set("Error", error)

    def _config(self, skill: str) -> dict[str, Any]:
        return dict(self.options.get("skills", {}).get(skill, {}))

    def _value(self, ctx: SkillContext, value: Any) -> Any:
        if isinstance(value, str) and value.startswith("$"):
            name = value[1:]
            return ctx.params[name] if name in ctx.params else self.state[name]
        return value

    async def _run(self, skill: str, ctx: SkillContext) -> Mapping[str, Any] | None:
        cfg = self._config(skill)
        duration = float(ctx.params.get("Duration", cfg.get("duration", 0.0)))
        try:
            if duration > 0:
                await ctx.sleep(duration)
            else:
                await ctx.wait_while_held()
                await asyncio.sleep(0)
        except asyncio.CancelledError:
            if cfg.get("ignore_halt"):
                await asyncio.shield(asyncio.sleep(float(cfg.get("halt_delay", 3600))))
            raise
        self.runs[skill] = self.runs.get(skill, 0) + 1
        if "Counter" in self.state.values:
            self.state.set("Counter", self.state["Counter"] + 1)
        if cfg.get("outcome", "success") == "failure":
            raise SkillFailure(str(cfg.get("reason", f"{skill} failed (test double)")))
        if cfg.get("set"):
            self.state.update({k: self._value(ctx, v) for k, v in cfg["set"].items()})
        results = cfg.get("results", {})
        return {k: self._value(ctx, v) for k, v in results.items()}


DRIVER = TestDoubleDriver
