"""The orchestrator's command-line verbs: ``browse``, ``discovery``, ``plan`` and ``run`` (see cli.py)."""

from __future__ import annotations

import asyncio
import json
import sys
from collections.abc import Callable, Coroutine, Sequence
from pathlib import Path
from typing import Any, TextIO

from ..bt.core import Node
from ..security.config import SecurityConfig
from .browse import DeviceHandle, ValueInfo
from .module import Module

__all__ = ["browse_main", "describe", "discovery_main", "plan_main", "run_main"]


def _value(info: ValueInfo) -> str:
    parts = [info.type or "?"]
    if info.unit:
        parts.append(info.unit)
    if info.range:
        parts.append(f"{info.range[0]:g}..{info.range[1]:g}")
    return f"{info.name}: {' '.join(parts)} = {info.current!r}"


def describe(devices: Sequence[DeviceHandle]) -> str:
    """What the devices offer, as a person reads it."""
    lines: list[str] = []
    for d in devices:
        ident = ", ".join(f"{k} {v}" for k, v in d.identification.items() if v)
        lines.append(f"device {d.name} at {d.endpoint}" + (f"  ({ident})" if ident else ""))
        if d.state:
            lines.append("  state")
            lines += [f"    {_value(v)}" for v in d.state.values()]
        if d.conditions:
            lines.append("  conditions")
            lines += [f"    {c.name} = {c.value}  [{c.predicate}]  {c.expression}" for c in d.conditions.values()]
        if d.capabilities:
            lines.append("  capabilities")
            lines += [f"    {c.name} <- realized by {', '.join(c.realized_by) or 'nothing'}"
                      for c in d.capabilities.values()]
        for s in d.skills.values():
            state = s.state.label if s.state else "?"
            lines.append(f"  skill {s.name}  [{state}]  priority {s.priority}, cost {s.cost:g}"
                         + (f"  -- {s.description}" if s.description else ""))
            lines += [f"    parameter {_value(p)}" for p in s.parameters.values()]
            lines += [f"    result    {_value(r)}" for r in s.results.values()]
            for kind in ("pre", "inv", "post"):
                for c in s.conditions.get(kind, {}).values():
                    lines.append(f"    {kind:4s}      {c.name} = {c.value}  [{c.predicate}]  {c.expression}")
        for m in d.methods.values():
            lines.append(f"  method {m.name}({', '.join(m.inputs)})")
    return "\n".join(lines) + "\n"


async def browse(endpoints: Sequence[str], discovery: str | None, as_json: bool, out: TextIO,
                 security: SecurityConfig | None = None) -> int:
    async with Module.connect(endpoints, discovery=discovery, security=security) as module:
        devices = list(module.devices.values())
        if not devices:
            print("error: the servers publish no skill devices", file=sys.stderr)
            return 1
        if as_json:
            out.write(json.dumps([d.to_json() for d in devices], indent=2) + "\n")
        else:
            out.write(describe(devices))
    return 0


def _connecting(main: Callable[[], Coroutine[Any, Any, int]]) -> int:
    """Run ``main``; a connection that fails, or an error in the user's input, is one line."""
    from .goals import GoalError

    try:
        return asyncio.run(main())
    except GoalError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.exit_code
    except (ConnectionError, OSError, TimeoutError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


def browse_main(endpoints: Sequence[str], discovery: str | None = None, as_json: bool = False,
                security: SecurityConfig | None = None) -> int:
    return _connecting(lambda: browse(endpoints, discovery, as_json, sys.stdout, security))


def discovery_main(host: str, port: int) -> int:
    from ..process import PortInUse, ensure_ports_free, run_until_signalled
    from .discovery import DiscoveryServer

    try:
        ensure_ports_free([(host, port)])
    except PortInUse as exc:
        print(f"error: {exc.strerror}", file=sys.stderr)
        return 1

    async def main(stop: asyncio.Event) -> int:
        async with DiscoveryServer(host, port) as lds:
            print(f"discovery server at {lds.endpoint}; Ctrl-C stops", flush=True)
            await stop.wait()
        return 0

    return asyncio.run(run_until_signalled(main))


def parse_dataflow(items: Sequence[str]) -> dict[str, str]:
    """``HMI.GetAxisPosition.Position=Axis.MoveAbsolute.Target`` items as a mapping."""
    flow = {}
    for item in items:
        source, sep, target = item.partition("=")
        if not sep or source.count(".") != 2 or target.count(".") != 2:
            raise ValueError(f"--dataflow {item!r}: expected Device.Skill.Result=Device.Skill.Parameter")
        flow[source.strip()] = target.strip()
    return flow


def plan_main(goals: Sequence[str], endpoints: Sequence[str], discovery: str | None = None,
              output: str = "plan-output", dataflow: Sequence[str] = (),
              security: SecurityConfig | None = None) -> int:
    """Backchain ``goals`` over the discovered skills from the current state; print the tree and
    write it as DOT and BehaviorTree.CPP XML (which ``run`` runs)."""
    from pathlib import Path

    from ..bt.render import render_dot, render_text
    from ..planning import plan
    from .goals import check_goals, world_state
    from .planning import ModuleFactory, module_library
    from .xmltrees import dump_module_xml

    flow = parse_dataflow(dataflow)

    async def main() -> int:
        async with Module.connect(endpoints, discovery=discovery, security=security) as module:
            factory = ModuleFactory(module, flow)
            library = module_library(module, factory, live=False)
            predicates = check_goals(module, goals, library)
            tree = plan(predicates, library, world_state(module), factory)
            out = Path(output)
            out.mkdir(parents=True, exist_ok=True)
            (out / "plan.dot").write_text(render_dot(tree), encoding="utf-8")
            (out / "plan.xml").write_text(dump_module_xml(tree, module), encoding="utf-8")
        print(render_text(tree, ascii=not sys.stdout.isatty()))
        print(f"wrote {out / 'plan.dot'} and {out / 'plan.xml'}")
        return 0

    return _connecting(main)


def run_main(tree_file: str | None, endpoints: Sequence[str], discovery: str | None = None, live: bool = True,
             timeout: float | None = None, blackboard: dict[str, Any] | None = None,
             goals: Sequence[str] = (), dataflow: Sequence[str] = (),
             security: SecurityConfig | None = None, operator_value: float | None = None,
             output: str | None = None, groot2: int | None = None, btlog: Path | None = None,
             grace: float = 0.0) -> int:
    """Run a BT.CPP XML tree naming remote skills, or plan one from ``goals`` (backchaining at
    run time); prints the live tree and the outcome; Ctrl-C halts the tree (exit 130).
    ``grace``: see ``Module.run``; skills left running by an earlier run are adopted or halted."""
    from ..bt.blackboard import Blackboard
    from ..bt.render import render_text
    from ..bt.xml import XMLTreeError, load_xml
    from ..planning import Planner
    from ..process import run_until_signalled
    from .cell import CellRunOptions, run_tree
    from .goals import check_goals
    from .planning import ModuleFactory, module_library

    flow = parse_dataflow(dataflow)

    async def main(stop: asyncio.Event) -> int:
        async with Module.connect(endpoints, discovery=discovery, security=security) as module:
            bb = Blackboard(blackboard or {})
            if goals:
                factory = ModuleFactory(module, flow)
                for key, value in factory.blackboard().items():
                    bb.set(key, value)
                library = module_library(module, factory)
                tree: Node = Planner(library, factory, check_goals(module, goals, library), name="Plan").build()
            else:
                try:
                    tree = load_xml(str(tree_file), module.registry(), bb)
                except XMLTreeError as exc:
                    print(f"error: {exc}", file=sys.stderr)
                    return 2
            options = CellRunOptions(operator_value=operator_value, interactive=operator_value is None
                                     and sys.stdin.isatty(), timeout=timeout, live=live, stop=stop,
                                     output=Path(output) if output else None, stem="run-tree",
                                     status_lines=lambda _m: [], groot2=groot2, btlog=btlog, grace=grace,
                                     adopt=True)
            outcome = await run_tree(module, tree, bb, options)
            sys.stdout.write(render_text(tree, ascii=not sys.stdout.isatty()))
            print(outcome.text())
            if outcome.result is not None:
                for entry in outcome.result.trace:
                    print(entry)
            for f in outcome.files:
                print(f"wrote {f}")
            return 130 if outcome.interrupted else 0 if outcome.ok else 1

    return _connecting(lambda: run_until_signalled(main))
