"""Composite skills: a module publishes a tree as a skill with the device-skill contract.

::

    task = CompositeSkill(
        "Deliver", lambda module, params: Sequence("Deliver", [module.skill("Station.Move", Target="{Target}")]),
        parameters={"Target": {"type": "Double", "min": 0, "max": 100, "default": -1, "unset": -1}},
        post=["Station.AtTarget"])
    server = await module.publish([task])        # Objects/<Module>/Skills/Deliver at server.endpoint

It reuses the device server: the module becomes a DeviceSpec whose driver's skill function
builds the tree (``build(module, params)``; the parameters are also on its blackboard), ticks it
with the module's event-driven loop until it finishes (SUCCESS: the results are read from the
blackboard entries named like them; FAILURE: the skill fails with the tree's reason), and on
cancellation (Halt, Abort) halts the tree and waits for the remote halts. State machine,
methods, CommandOp, events and refusals are therefore exactly those of a device skill.

The pre/inv/post conditions are the tree's goal conditions: names of remote conditions
(``"Station.AtTarget"``, published with the remote predicate) or ``{name: expression}`` over
remote variables (``{"Far": "Station.Position > 50"}``). The remote values they read are mirrored
into the module's state (``Station__AtTarget``, ``contract.state_mirror``) from the module's
monitor, so the module server evaluates and publishes the conditions like any device.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..bt.blackboard import Blackboard
from ..bt.core import Node
from ..conditions import compile_expression
from ..contract import CONDITION_FOLDERS, condition_mirror, mirrored_reference, state_mirror
from ..drivers.base import DeviceState, Driver, SkillContext, SkillFailure, SkillFunction
from ..model import ConditionSpec, DeviceSpec, ParameterSpec, ResultSpec, SkillSpec, StateVarSpec
from ..security.config import SecurityConfig
from ..server.device import DeviceServer
from .monitor import Change
from .view import ModuleView

__all__ = ["CompositeSkill", "ModuleSpec", "publish"]

TreeFactory = Callable[["ModuleView", Mapping[str, Any]], Node]
Conditions = Sequence[str] | Mapping[str, str]


@dataclass
class CompositeSkill:
    """A tree published as a skill; see the module docstring."""

    name: str
    build: TreeFactory
    parameters: dict[str, dict[str, Any]] = field(default_factory=dict)
    results: dict[str, dict[str, Any]] = field(default_factory=dict)
    pre: Conditions = ()
    inv: Conditions = ()
    post: Conditions = ()
    description: str = ""
    priority: int = 0
    cost: float = 1.0


class ModuleSpec(DeviceSpec):
    """A DeviceSpec whose mirrored state variables ``Dev__Var`` are also readable as ``Dev.Var``."""

    def name_map(self) -> dict[str, str]:
        names = super().name_map()
        for n in self.state:
            ref = mirrored_reference(n)
            if ref is not None:
                names[ref] = n
        return names


class ModuleDriver(Driver):
    """Runs composite skills: one tree per Start, ticked by the module."""

    def __init__(self, spec: DeviceSpec, state: DeviceState, module: ModuleView, skills: Mapping[str, CompositeSkill]):
        super().__init__(spec, state)
        self.module = module
        self.composites = dict(skills)
        self._blackboards: dict[str, Blackboard] = {}

    def _results(self, skill: str) -> dict[str, Any]:
        bb = self._blackboards.get(skill)
        results = self.composites[skill].results
        return {} if bb is None else {r: bb[r] for r in results if r in bb}

    def skill_function(self, skill: str) -> SkillFunction:
        comp = self.composites[skill]

        async def run(ctx: SkillContext) -> Mapping[str, Any] | None:
            bb = self._blackboards[skill] = Blackboard(dict(ctx.params))
            tree = comp.build(self.module, dict(ctx.params))
            result = await self.module.run(tree, blackboard=bb)  # cancelled: halts the tree first
            if not result.ok:
                raise SkillFailure(result.failure_reason or f"{comp.name} failed")
            return self._results(skill)

        return run

    def final_results(self, skill: str, ctx: SkillContext) -> Mapping[str, Any] | None:
        """The postcondition came true and halted the tree: what it wrote to the blackboard so far."""
        return self._results(skill)

    def method_function(self, method: str) -> Any:
        raise AttributeError(method)


def _condition_items(conds: Conditions, module: ModuleView) -> list[tuple[str, str, str | None]]:
    """(condition name, expression, predicate) for each goal condition."""
    out: list[tuple[str, str, str | None]] = []
    if isinstance(conds, Mapping):
        for name, expr in conds.items():
            out.append((name, expr, None))
        return out
    for ref in conds:
        handle = module.conditions.get(ref)
        if handle is None:
            raise KeyError(f"{ref!r} is not a condition of the module's devices")
        out.append((condition_mirror(ref), ref, handle.predicate or None))
    return out


async def publish(module: ModuleView, skills: Sequence[CompositeSkill], *, host: str = "127.0.0.1",
                  port: int = 0, security: SecurityConfig | None = None) -> DeviceServer:
    """Start the module's server with these composite skills; returns the DeviceServer.

    ``security``: the server's secure mode (README: Secure mode), as for any device server; by
    default the module's own connections' setting (secure modules publish securely)."""
    state_vars: dict[str, StateVarSpec] = {}
    conditions: dict[str, ConditionSpec] = {}
    mirrors: dict[str, str] = {}  # remote reference -> the module's state variable
    skill_specs: dict[str, SkillSpec] = {}
    for comp in skills:
        kinds: dict[str, list[str]] = {}
        for kind in CONDITION_FOLDERS:
            kinds[kind] = []
            for cname, expr, predicate in _condition_items(getattr(comp, kind), module):
                compiled = compile_expression(expr)
                for ref in compiled.names:
                    if "." not in ref or ref in comp.parameters:
                        continue  # the composite's own parameter
                    var = state_mirror(ref)
                    if var not in state_vars:
                        module.resolve(ref)  # KeyError for a name no device has
                        dev_name, _, rest = ref.partition(".")
                        info = module.devices[dev_name].state.get(rest)
                        remote = info.spec if info is not None else StateVarSpec(type="Boolean")
                        state_vars[var] = StateVarSpec(type=remote.type, unit=remote.unit, length=remote.length,
                                                       description=f"mirror of {ref}")
                        mirrors[ref] = var
                if cname in conditions and conditions[cname].expr != expr:
                    raise ValueError(f"condition {cname} is defined twice")
                conditions[cname] = ConditionSpec(expr=expr, predicate=predicate)
                kinds[kind].append(cname)
        skill_specs[comp.name] = SkillSpec(
            description=comp.description,
            parameters={k: ParameterSpec(**v) for k, v in comp.parameters.items()},
            results={k: ResultSpec(**v) for k, v in comp.results.items()},
            pre=kinds["pre"], inv=kinds["inv"], post=kinds["post"], priority=comp.priority, cost=comp.cost,
        )
    spec = ModuleSpec(device=module.name, driver="module", description=f"module orchestrator {module.name}",
                      state=state_vars, conditions=conditions, skills=skill_specs,
                      options={"halt_timeout": 10.0})
    state = DeviceState(spec)
    driver = ModuleDriver(spec, state, module, {c.name: c for c in skills})
    for ref, var in mirrors.items():
        conn, nid = module.resolve(ref)
        value = conn.values.get(nid)
        if value is not None:
            state.set(var, value)

    def changed(change: Change) -> None:
        skill_state = change.kind == "skill"
        var = mirrors.get(f"{change.key}.StateCur" if skill_state else change.key)
        if var is not None and change.value is not None:
            state.set(var, int(change.value) if skill_state else change.value)

    module.monitor.listen(changed)
    if security is None:
        security = SecurityConfig(secure=module.connection_options.get("security", SecurityConfig()).secure)
    server = DeviceServer(spec, driver, host=host, port=port, security=security)
    await server.start()
    return server
