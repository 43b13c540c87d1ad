"""The cell runner: runs the task of any cell file on its devices, from what the servers publish.

``await run_cell(endpoints, cell, cell_file, options)`` connects a :class:`Module`, and then:

- writes the task's fixed parameters (``task.parameters``) with the types the servers declare
  (:func:`parameter_types`), so that the devices' conditions judge the task's real targets;
- composes the tree: by backchaining from ``task.goals`` (a :class:`~opcua_skills.planning.Planner`
  over the discovered skills, expanded at run time), or from ``task.tree``, a BehaviorTree.CPP
  XML file of remote skills (relative to the cell file); ``task.dataflow`` carries results to
  parameters through the blackboard in both;
- answers operators: a device that publishes the operator-panel contract (:func:`operator_panels`:
  state ``Request``, ``Waiting``, writable ``Entry``, method ``Confirm``; optionally ``Clear``
  and ``Cancel``) gets its answers from ``options.operator_value``, the prompt
  (``options.interactive``), or any other OPC UA client or the dashboard. Earlier answers are
  never reused: every panel's ``Clear`` is called before the task, and a condition reading a
  parameter the data flow feeds counts only once this run has fed it (:class:`TaskFactory`);
- ticks the tree, with the live tree in the terminal, until it ends, times out or ``options.stop``
  is set (the tree is then halted and the halts awaited: ``CellOutcome.interrupted``);
- with a lingering dashboard (``options.web``), offers a restart there after the task ended
  (:class:`~opcua_skills.client.control.TaskControl`): the same tree runs again, in the same
  process, from the current state - what already holds is not redone, no earlier answer is
  cleared; the outcome is the last run's;
- writes the final tree as DOT and BehaviorTree.CPP XML, which ``opcua-skills run`` runs again.

Nothing here knows a device by its name: a cell's devices are whatever its servers publish.
"""

from __future__ import annotations

import asyncio
import contextlib
import sys
import time
from collections.abc import Awaitable, Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from asyncua import ua

from ..bt.blackboard import Blackboard
from ..bt.core import RUNNING, SUCCESS, Node
from ..bt.render import render_dot, render_text
from ..conditions import compile_expression
from ..model import CellSpec
from ..planning import PredicateCondition
from .browse import ConditionHandle, DeviceHandle
from .control import TaskControl
from .module import Module
from .planning import ModuleFactory
from .remote import RemoteCondition, RemoteSkill
from .ticker import RunResult

if TYPE_CHECKING:
    from ..security.config import SecurityConfig


class _Log(Protocol):
    def add(self, kind: str, source: str, text: str, user: str = "") -> Any: ...


class TaskPage(Protocol):
    """What the runner needs of the page that shows its task to people (``web.Dashboard``)."""

    @property
    def url(self) -> str: ...
    @property
    def feed(self) -> _Log: ...
    def show(self, tree: Node | None) -> None: ...
    def offer(self, control: TaskControl) -> None: ...
    async def stop(self) -> None: ...


class PageOptions(Protocol):
    """How the runner brings its page up and keeps it after the task (``web.serve.WebOptions``)."""

    linger_s: float | None

    async def start(self, module: Module) -> TaskPage: ...
    async def linger(self, stop: asyncio.Event | None = None) -> None: ...

__all__ = [
    "CellOutcome",
    "CellRunOptions",
    "Changes",
    "TaskError",
    "TaskFactory",
    "ThisRunCondition",
    "operator_panels",
    "parameter_types",
    "run_cell",
    "run_tree",
    "task_tree",
    "write_task_parameters",
]

PANEL_STATE = ("Request", "Waiting", "Entry")


class TaskError(ValueError):
    """The cell's task does not fit the devices that are served (the message says how)."""


@dataclass
class CellRunOptions:
    operator_value: float | None = None
    """Answer every operator request with this value (None: the prompt or another client)."""
    interactive: bool = False
    """Ask the person at the terminal (the live view pauses while the prompt waits)."""
    operator_timeout: float | None = None
    """Cancel a request nobody answered within this many seconds (None: wait)."""
    timeout: float | None = None
    """Halt the tree and fail after this many seconds (None: no limit)."""
    live: bool = True
    output: Path | None = Path("cell-output")
    stem: str = "cell-tree"
    """The final tree is written to ``output/<stem>.dot`` and ``.xml``."""
    say: Callable[[str], None] = print
    security: SecurityConfig | None = None
    web: PageOptions | None = None
    """Serve the dashboard beside the task (the operator then also answers on the page)."""
    status_lines: Callable[[Module], list[str]] | None = None
    """Lines under the live tree (default: every device's state variables)."""
    helpers: list[Callable[[Module], Awaitable[None]]] = field(default_factory=list)
    """Coroutines run beside the task and cancelled after it (e.g. the demo's fault injector)."""
    stop: asyncio.Event | None = None
    """Set it to halt the task (Ctrl-C): the outcome is then ``interrupted``."""
    groot2: int | None = None
    """Serve the live tree to Groot2 on this port and the next (0: ports the OS picks)."""
    btlog: Path | None = None
    """Also record the run as a BehaviorTree.CPP ``.btlog`` file for Groot2's replay."""
    grace: float = 0.0
    """Wait this long for a device that drops out before the task fails (``Module.run``)."""
    adopt: bool = False
    """Adopt the skills an earlier run left running, or halt them (``Module.run``)."""


@dataclass
class CellOutcome:
    result: RunResult | None
    """None when interrupted."""
    tree: Node
    interrupted: bool = False
    halted: list[str] = field(default_factory=list)
    """The skills that were running when the task was interrupted (and were halted)."""
    final: list[str] = field(default_factory=list)
    """The status lines after the task."""
    files: list[str] = field(default_factory=list)
    unanswered: list[str] = field(default_factory=list)
    """Requests the run cancelled for want of an answer, in words (a panel's own reason for the
    Cancel, "declined", would blame an operator nobody was)."""

    @property
    def ok(self) -> bool:
        return self.result is not None and self.result.ok

    def text(self) -> str:
        if self.interrupted:
            halted = ", ".join(self.halted) or "no skill was running"
            return f"interrupted: the tree was halted ({halted})"
        if not self.ok and self.unanswered:
            return f"{self.result} - {'; '.join(self.unanswered)}"
        return str(self.result)


# -- what the servers declare -------------------------------------------------------------------


def parameter_types(module: Module) -> dict[str, str]:
    """``Device.Skill.Parameter`` -> the OPC UA type name its server declares (``Double``, ...)."""
    return {f"{key}.{name}": info.type for key, handle in module.skills.items()
            for name, info in handle.parameters.items()}


_PY = {"Boolean": bool, "Float": float, "Double": float, "String": str}


def typed_variant(type_name: str, value: Any, what: str) -> ua.Variant:
    """``value`` as a Variant of the declared type; TaskError when it cannot be one."""
    try:
        variant_type = ua.VariantType[type_name]
    except KeyError:
        raise TaskError(f"{what}: the server declares type {type_name!r}, which this client cannot write") from None
    convert = _PY.get(type_name, int)

    def one(v: Any) -> Any:
        if convert is not str and isinstance(v, str) or convert is not bool and isinstance(v, bool):
            raise TaskError(f"{what}: {v!r} is not a {type_name}")
        if convert is int and isinstance(v, float) and not v.is_integer():
            raise TaskError(f"{what}: {v!r} is not a whole number ({type_name})")
        try:
            return convert(v)
        except (TypeError, ValueError):
            raise TaskError(f"{what}: {v!r} is not a {type_name}") from None

    return ua.Variant([one(v) for v in value] if isinstance(value, list) else one(value), variant_type)


def _check_task_keys(module: Module, cell: CellSpec) -> None:
    types = parameter_types(module)
    for key, params in cell.task.parameters.items():
        if key not in module.skills:
            raise TaskError(f"task.parameters: no skill {key} on the servers; skills: {', '.join(sorted(module.skills))}")
        for name in params:
            if f"{key}.{name}" not in types:
                known = ", ".join(module.skills[key].parameters) or "none"
                raise TaskError(f"task.parameters: {key} has no parameter {name} (parameters: {known})")
    for source, target in cell.task.dataflow.items():
        skill, _, result = source.rpartition(".")
        if skill not in module.skills or result not in module.skills[skill].results:
            raise TaskError(f"task.dataflow: {source} names no result of a served skill")
        if target not in types:
            raise TaskError(f"task.dataflow: {target} names no parameter of a served skill")


async def write_task_parameters(module: Module, cell: CellSpec) -> None:
    """Write the task's fixed parameters to the skills' ParameterSets, typed as the servers declare."""
    _check_task_keys(module, cell)
    types = parameter_types(module)
    for key, params in cell.task.parameters.items():
        for name, value in params.items():
            what = f"task.parameters: {key}.{name}"
            conn, nid = module.resolve(f"{key}.{name}")
            try:
                await conn.write(nid, typed_variant(types[f"{key}.{name}"], value, what))
            except ua.UaStatusCodeError as exc:
                raise TaskError(f"{what} = {value!r} refused by the server: {type(exc).__name__}") from None
    if cell.task.parameters:
        await asyncio.sleep(0.05)  # the conditions that read them are re-published by subscription


# -- composing the tree -------------------------------------------------------------------------


class ThisRunCondition(PredicateCondition):
    """A predicate true when one of its remote conditions is; one that reads a data-flow target
    parameter counts only once this run has fed it and the skill that takes it has ended since
    (``fed``: the blackboard key and that skill's name; the condition says whether it succeeded)."""

    def __init__(self, predicate: str, alternatives: list[tuple[RemoteCondition, tuple[str, str] | None]],
                 factory: TaskFactory) -> None:
        super().__init__(predicate)
        self.alternatives = alternatives
        self.factory = factory

    def _fresh(self, fed: tuple[str, str] | None) -> bool:
        if fed is None:
            return True
        key, consumer = fed
        fed_at = self.factory.fed_at.get(key)
        ended_at = self.factory.module.monitor.skills[consumer].final_seen_at
        return fed_at is not None and ended_at is not None and ended_at > fed_at

    def check(self) -> bool:
        return any(node.tick() is SUCCESS and self._fresh(fed) for node, fed in self.alternatives)


class TaskFactory(ModuleFactory):
    """ModuleFactory for a cell's task: a condition that reads a parameter the data flow feeds
    holds only once this run has fed it (:class:`ThisRunCondition`), so that no answer of an
    earlier run is taken for this one's."""

    def __init__(self, module: Module, dataflow: Mapping[str, str], parameters: Mapping[str, Mapping[str, Any]],
                 ) -> None:
        super().__init__(module, dataflow=dataflow, parameters=parameters)
        self.run_blackboard = Blackboard(self.blackboard())
        self.fed_at: dict[str, float] = {}
        self.run_blackboard.subscribe(self._fed_now)

    def _fed_now(self, key: str, value: Any) -> None:
        if value is not None:
            self.fed_at[key] = time.perf_counter()

    def _fed(self, cond: ConditionHandle) -> tuple[str, str] | None:
        """The blackboard key of a data-flow target that ``cond`` reads, and the skill taking it."""
        names = compile_expression(cond.expression).names if cond.expression else set()
        for target in self.dataflow.values():
            dev, skill, param = target.split(".")
            if dev == cond.device and (param in names or f"{skill}.{param}" in names):
                return target.replace(".", "_"), f"{dev}.{skill}"
        return None

    def condition(self, predicate: str) -> Node:
        conds = sorted((c for c in self.module.conditions.values()
                        if c.predicate == predicate and c.connection is not None and c.connection.connected),
                       key=lambda c: c.qualified_name)
        fed = [self._fed(c) for c in conds]
        if not any(fed):
            return super().condition(predicate)
        alternatives = [(RemoteCondition(c, name=c.qualified_name), f) for c, f in zip(conds, fed, strict=True)]
        return ThisRunCondition(predicate, alternatives, self)


def task_tree(module: Module, cell: CellSpec, cell_file: str | Path | None = None) -> tuple[Node, Blackboard]:
    """The cell's task as a tree, and its blackboard (TaskError: no task, or one that cannot load)."""
    from ..bt.xml import XMLTreeError, load_xml
    from ..planning import Planner

    factory = TaskFactory(module, dataflow=cell.task.dataflow, parameters=cell.task.parameters)
    blackboard = factory.run_blackboard
    if cell.task.goals and cell.task.tree:
        raise TaskError("the task has both goals and a tree: give one")
    if cell.task.goals:
        from .goals import check_goals
        from .planning import module_library

        library = module_library(module, factory)
        goals = check_goals(module, cell.task.goals, library)
        return Planner(library, factory, goals, name=cell.cell).build(), blackboard
    if cell.task.tree:
        base = Path(cell_file).resolve().parent if cell_file is not None else Path.cwd()
        try:
            return load_xml(base / cell.task.tree, module.registry(), blackboard), blackboard
        except XMLTreeError as exc:
            raise TaskError(str(exc)) from None
    raise TaskError("the cell has no task: give task.goals or task.tree")


# -- operators ----------------------------------------------------------------------------------


def operator_panels(module: Module) -> list[DeviceHandle]:
    """The devices that publish the operator-panel contract (request, waiting flag, entry, Confirm)."""
    return [d for d in module.devices.values()
            if all(v in d.state for v in PANEL_STATE) and "Confirm" in d.methods]


class Changes:
    """An awaitable "something changed" over every connection of a module."""

    def __init__(self, module: Module) -> None:
        self._event = asyncio.Event()
        self._off = [conn.on_change(lambda _nid, _value: self._event.set()) for conn in module.connections.values()]

    async def wait(self) -> None:
        await self._event.wait()
        self._event.clear()

    def close(self) -> None:
        for off in self._off:
            off()


class _Operators:
    """Answers the panels' requests (see CellRunOptions); ``prompting`` pauses the live view."""

    def __init__(self, module: Module, options: CellRunOptions, notify: Callable[[str, str], None]) -> None:
        self.module = module
        self.options = options
        self.notify = notify  # (device, text): the terminal and the dashboard's log
        self.panels = operator_panels(module)
        self.prompting = False
        self.before_prompt: Callable[[], None] = lambda: None
        self.unanswered: list[str] = []
        """Requests this run cancelled for want of an answer (``operator_timeout``), in words: a
        panel's own reason for the Cancel ("declined") would blame the operator."""

    async def clear(self) -> None:
        """Call every panel's ``Clear`` and wait until the subscription shows its effect, so
        that the first tick judges the cleared conditions."""
        changes = Changes(self.module)
        try:
            for panel in self.panels:
                if "Clear" not in panel.methods:
                    continue
                await panel.call("Clear")
                nodes = [c.nodeid for c in panel.conditions.values()] + [v.nodeid for v in panel.state.values()]
                now = dict(zip(nodes, await panel.connection.read_many(nodes), strict=True))
                with contextlib.suppress(TimeoutError):
                    async with asyncio.timeout(2.0):
                        while any(panel.connection.values.get(n) != v for n, v in now.items()):
                            await changes.wait()
        finally:
            changes.close()

    def _ask(self, panel: DeviceHandle) -> str:
        entry = panel.state["Entry"]
        extra = " ".join(x for x in (entry.unit or "", f"{entry.range[0]:g}..{entry.range[1]:g}"
                                     if entry.range else "") if x)
        return f"{panel.name}: {panel.state['Request'].current or 'a value'}" + (f" ({extra})" if extra else "") + ": "

    async def _answer(self, panel: DeviceHandle, value: Any) -> None:
        entry = panel.state["Entry"]
        conn, nid = self.module.resolve(f"{panel.name}.Entry")
        await conn.write(nid, typed_variant(entry.type, value, f"{panel.name}.Entry"))
        await panel.call("Confirm")

    async def _serve(self, panel: DeviceHandle) -> None:
        o = self.options
        if o.operator_value is not None:
            self.notify(panel.name, f"operator enters {o.operator_value:g}")
            await self._answer(panel, o.operator_value)
            return
        if not o.interactive:
            self.notify(panel.name, f"waits for an operator: {panel.state['Request'].current!r} (answer on the "
                        "dashboard or any OPC UA client: write Entry, call Confirm)")
            await asyncio.Event().wait()
        loop = asyncio.get_running_loop()
        self.prompting = True
        self.before_prompt()
        try:
            while True:
                text = await loop.run_in_executor(None, input, "\n" + self._ask(panel))
                try:
                    await self._answer(panel, float(text))
                    return
                except (ValueError, ua.UaError, ConnectionError) as exc:  # refused: say why, ask again
                    print(f"refused: {exc}", flush=True)
        finally:
            self.prompting = False

    async def run(self) -> None:
        changes = Changes(self.module)
        try:
            while True:
                for panel in self.panels:
                    if panel.state["Waiting"].current:
                        await self._one(panel, changes)
                await changes.wait()
        finally:
            changes.close()

    async def _one(self, panel: DeviceHandle, changes: Changes) -> None:
        """Serve one request until it is answered (here or by another client) or times out."""
        loop = asyncio.get_running_loop()
        timeout = self.options.operator_timeout
        deadline = None if timeout is None else loop.time() + timeout
        serve = asyncio.ensure_future(self._serve(panel))
        told = False
        try:
            while panel.state["Waiting"].current:
                remaining = None if deadline is None else deadline - loop.time()
                if remaining is not None and remaining <= 0:
                    self.notify(panel.name, f"no answer from the operator within {timeout:g} s "
                                "(--operator-timeout): the request is cancelled")
                    self.unanswered.append(f"nobody answered {panel.name} within {timeout:g} s, so the "
                                           "request was cancelled (--operator-timeout)")
                    if "Cancel" in panel.methods:
                        await panel.call("Cancel")
                    break
                if serve.done() and not told and not serve.cancelled() and serve.exception() is not None:
                    told = True
                    self.notify(panel.name, f"the answer was refused: {serve.exception()}")
                change = asyncio.ensure_future(changes.wait())
                waits = {change} if serve.done() else {serve, change}
                await asyncio.wait(waits, timeout=remaining, return_when=asyncio.FIRST_COMPLETED)
                change.cancel()
        finally:
            serve.cancel()
            await asyncio.gather(serve, return_exceptions=True)
        while panel.state["Waiting"].current:
            await changes.wait()


# -- the terminal -------------------------------------------------------------------------------


def device_lines(module: Module) -> list[str]:
    """One line per device: its state variables (numbers to 3 decimals)."""
    def fmt(v: Any) -> str:
        if isinstance(v, float):
            return f"{v:.3f}"
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return repr(v) if isinstance(v, str) else str(v)

    width = max((len(n) for n in module.devices), default=0)
    return [f"{d.name:<{width}}  " + " ".join(f"{k}={fmt(v.current)}" for k, v in d.state.items())
            for d in module.devices.values()]


class _LiveView:
    """The tree and the status lines, repainted in a terminal (printed when they change otherwise)."""

    def __init__(self, module: Module, tree: Node, lines: Callable[[Module], list[str]],
                 say: Callable[[str], None]) -> None:
        self.module, self.tree, self.lines, self.say = module, tree, lines, say
        self.tty = sys.stdout.isatty()

    def frame(self) -> str:
        return render_text(self.tree) + "\n" + "\n".join(self.lines(self.module))

    def paint(self) -> None:
        self.say(("\x1b[2J\x1b[H" if self.tty else "") + self.frame())

    async def run(self, operators: _Operators) -> None:
        last = ""
        while True:
            if operators.prompting:  # the prompt stays visible
                await asyncio.sleep(0.1)
            elif self.tty:
                self.paint()
                await asyncio.sleep(0.25)
            else:
                shape = render_text(self.tree)
                if shape != last:
                    self.say(self.frame() + "\n")
                    last = shape
                await asyncio.sleep(0.5)


# -- running ------------------------------------------------------------------------------------


async def run_cell(endpoints: list[str], cell: CellSpec, cell_file: str | Path | None,
                   options: CellRunOptions | None = None) -> CellOutcome:
    """Connect to the cell's devices and run its task (see the module docstring)."""
    o = options or CellRunOptions()
    async with Module.connect(endpoints, name=cell.cell, security=o.security) as module:
        await write_task_parameters(module, cell)
        tree, blackboard = task_tree(module, cell, cell_file)
        return await run_tree(module, tree, blackboard, o)


async def run_tree(module: Module, tree: Node, blackboard: Blackboard, options: CellRunOptions) -> CellOutcome:
    """Tick ``tree`` on ``module`` with the operators answered, the live view, the helpers and
    the dashboard of ``options``; write the final tree (when ``options.output`` is set)."""
    o = options
    dashboard = await o.web.start(module) if o.web is not None else None

    def notify(source: str, text: str) -> None:
        o.say(f"{source} {text}")
        if dashboard is not None:
            dashboard.feed.add("operator", source, text)

    operators = _Operators(module, o, notify)
    lines = o.status_lines or device_lines
    outcome = CellOutcome(None, tree)
    control = TaskControl(tree.name)
    try:
        await operators.clear()
        tasks = [asyncio.ensure_future(h(module)) for h in o.helpers]
        tasks.append(asyncio.ensure_future(operators.run()))
        if dashboard is not None:
            dashboard.show(tree)
            dashboard.offer(control)
            o.say(f"dashboard at {dashboard.url}")
        if o.live:
            view = _LiveView(module, tree, lines, o.say)
            operators.before_prompt = view.paint
            tasks.append(asyncio.ensure_future(view.run(operators)))
        try:
            while True:
                control.started()
                operators.unanswered.clear()
                outcome.result, outcome.halted = await _run(module, tree, blackboard, o, control.stop_requested)
                outcome.interrupted = outcome.result is None
                by_page = outcome.interrupted and control.stop_requested.is_set()
                outcome.unanswered = list(operators.unanswered)
                why = (outcome.result.failure_reason if outcome.result else
                       f"stopped by {control.stopped_by}: " + outcome.text() if by_page else outcome.text())
                if not outcome.ok and outcome.unanswered:
                    why += " - " + "; ".join(outcome.unanswered)
                control.ended(outcome.ok, why)
                if dashboard is None or o.web is None:
                    break
                if not outcome.ok:
                    dashboard.feed.add("tree", tree.name, control.last.text if control.last else outcome.text())
                if not o.web.linger_s or (outcome.interrupted and not by_page):
                    break
                o.say(f"{outcome.text()}; the dashboard stays at {dashboard.url} (Ctrl-C ends; "
                      "an Operator may restart the task there)")
                who = await _linger_or_restart(o.web, control, o.stop)
                if who is None:
                    break
                o.say(f"{who} restarts the task (run {control.runs + 1}) from the current state")
                tree.reset()  # every node afresh; the conditions that hold skip their steps
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
    finally:
        if dashboard is not None:
            await dashboard.stop()
    outcome.final = lines(module)
    if o.output is not None:
        outcome.files = write_tree_files(tree, module, o.output, o.stem)
    return outcome


async def _linger_or_restart(web: PageOptions, control: TaskControl, stop: asyncio.Event | None) -> str | None:
    """Keep the dashboard serving (``web.linger``) until it ends (None) or someone restarts the
    task there (who)."""
    linger = asyncio.ensure_future(web.linger(stop))
    restart = asyncio.ensure_future(control.next_restart())
    try:
        await asyncio.wait({linger, restart}, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for t in (linger, restart):
            t.cancel()
        await asyncio.gather(linger, restart, return_exceptions=True)
    return restart.result() if restart.done() and not restart.cancelled() else None


async def _run(module: Module, tree: Node, blackboard: Blackboard, o: CellRunOptions,
               halt: asyncio.Event | None = None) -> tuple[RunResult | None, list[str]]:
    """The run's result, or None and the halted skills when ``o.stop`` (or ``halt``) was set first."""
    run = asyncio.ensure_future(module.run(
        tree, blackboard=blackboard, timeout=o.timeout, groot2=o.groot2, btlog=o.btlog, grace=o.grace, adopt=o.adopt,
        on_groot2=lambda port: o.say(f"Groot2 can attach: 127.0.0.1, server port {port}, publisher port {port + 1}")))
    events = [e for e in (o.stop, halt) if e is not None]
    if not events:
        return await run, []
    stops = [asyncio.ensure_future(e.wait()) for e in events]
    try:
        await asyncio.wait({run, *stops}, return_when=asyncio.FIRST_COMPLETED)
    finally:
        for stop in stops:
            stop.cancel()
    if run.done():
        return run.result(), []
    halted = [n.name for n in tree.iterate() if isinstance(n, RemoteSkill) and n.status is RUNNING]
    t0 = time.perf_counter()
    run.cancel()  # halts the tree and waits for the remote halts
    with contextlib.suppress(asyncio.CancelledError):
        await run
    o.say(f"interrupted: halted {', '.join(halted) or 'nothing'} in {time.perf_counter() - t0:.2f} s")
    return None, halted


def write_tree_files(tree: Node, module: Module, output: Path, stem: str) -> list[str]:
    """``output/<stem>.dot`` and ``.xml`` (the XML loads back with ``opcua-skills run``)."""
    from .xmltrees import dump_module_xml

    output.mkdir(parents=True, exist_ok=True)
    dot, xml = output / f"{stem}.dot", output / f"{stem}.xml"
    dot.write_text(render_dot(tree), encoding="utf-8")
    xml.write_text(dump_module_xml(tree, module), encoding="utf-8")
    return [str(dot), str(xml)]
