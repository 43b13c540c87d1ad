"""``opcua-skills demo``: the paper's production module, end to end, in one process.

Four device servers (safety base, linear axis, robot arm, operator panel; each its own OPC UA
server and port) and the module orchestrator. The task of ``devices/cell.yaml`` - move the axis
to the operator's position, then the robot to its pose - runs as a behavior tree of remote
skills: SafetyOk heads it with the highest priority (the paper's BASE); the axis' precondition
"a target is set" is satisfied by the HMI's GetAxisPosition (a simulated operator answers, or
you at the prompt with ``--interactive``); its invariant "no error and powered on" is restored
by Reset and PowerOn after the fault the demo injects during the move. The tree and the device
states are shown live; the run ends with a summary and exit code 0 on success.
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import json
import secrets
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .bt import (
    ExpressionCondition,
    Fallback,
    Node,
    ReactiveSequence,
    Retry,
    Sequence,
    skill_bt,
)
from .bt.render import render_dot, render_text
from .client import Module
from .model import CellSpec, DeviceSpec, load_cell
from .security.config import SecurityConfig
from .security.pki import TrustList, ensure_certificate
from .security.roles import Role
from .security.users import UserStore
from .server import DeviceServer
from .statemachine import State, Transition

if TYPE_CHECKING:
    from .web.serve import WebOptions

__all__ = ["DemoOptions", "DemoSummary", "TaskOutcome", "paper_tree", "run_cell_task", "run_demo"]

CELL_FILE = Path(__file__).resolve().parent / "devices" / "cell.yaml"


@dataclass
class DemoOptions:
    cell: Path = CELL_FILE
    realtime: bool = False
    interactive: bool = False
    fault: bool = True
    gui: bool = False
    trace: Path | None = None
    output: Path = Path("demo-output")
    operator_target: float = 0.6
    live: bool = True
    planner: bool = True
    """Compose the task by backchaining from the cell's goals (False: the hand-written paper_tree)."""
    timeout: float = 120.0
    emergency_stop_at: float | None = None
    """Trip the emergency stop when the axis passes this position (tests, and the curious)."""
    web: WebOptions | None = None
    """Serve the dashboard beside the module; the operator then answers on the page."""
    print: Callable[[str], None] = print
    secure: bool = False  # secure mode for every device; the demo trusts its own applications
    security: SecurityConfig | None = None  # the orchestrator's settings (run_cell_task)
    grace: float = 0.0
    """run_cell_task: wait this long for a device that drops out (`cell run --grace`)."""


@dataclass
class DemoSummary:
    outcome: str
    failure_reason: str
    simulated_s: float
    wall_s: float
    skills_run: dict[str, int] = field(default_factory=dict)
    faults_injected: int = 0
    faults_recovered: int = 0
    final: dict[str, Any] = field(default_factory=dict)
    max_axis_velocity: float = 0.0
    estop_reaction_ms: float | None = None
    """Emergency stop pressed -> the first running skill in Stopping at its server."""
    files: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.outcome == "SUCCESS"

    def text(self) -> str:
        lines = [
            f"outcome           {self.outcome}" + (f" ({self.failure_reason})" if self.failure_reason else ""),
            f"simulated time    {self.simulated_s:.2f} s",
            f"wall time         {self.wall_s:.2f} s",
            "skills run        " + ", ".join(f"{k} x{v}" for k, v in sorted(self.skills_run.items())),
            f"faults recovered  {self.faults_recovered} of {self.faults_injected} injected",
        ]
        if self.estop_reaction_ms is not None:
            lines.append(f"emergency stop    running skill stopping after {self.estop_reaction_ms:.1f} ms")
        lines += [f"{k:<17} {v}" for k, v in self.final.items()]
        lines += [f"wrote             {f}" for f in self.files]
        return "\n".join(lines)


def paper_tree(module: Module, cell: CellSpec) -> Node:
    """The paper's module tree (its 4DIAC figure), hand-written from the cell's devices.

    ``ReactiveSequence(SafetyOk, Sequence(MoveAxisToPos, MoveRobotToPose))`` where
    MoveAxisToPos is Skill_BT with the precondition pattern ``Fallback(target known,
    HMI.GetAxisPosition)`` and the invariant ``Fallback(NoError, Reset), Fallback(PoweredOn,
    PowerOn)`` around Axis.MoveAbsolute; the operator's answer reaches the axis through the
    blackboard key ``axis_target``.
    """
    ensure_target = Fallback("EnsureAxisTarget", [
        ExpressionCondition("axis_target >= 0", name="AxisTargetKnown"),
        module.skill("HMI.GetAxisPosition", Position="{axis_target}"),
    ])
    ensure_inv = Sequence("EnsureNoErrorsPowerOn", [
        Fallback("EnsureNoError", [module.condition("Axis.NoError"), module.skill("Axis.Reset")]),
        Fallback("EnsurePoweredOn", [module.condition("Axis.PoweredOn"), module.skill("Axis.PowerOn")]),
    ])
    axis = skill_bt([ensure_target], [ensure_inv], [module.condition("Axis.AtTarget")],
                    module.skill("Axis.MoveAbsolute", Target="{axis_target}"), name="MoveAxisToPos")
    robot_bt = skill_bt([], [], [module.condition("Robot.AtTarget")],
                        module.skill("Robot.MoveTo", **cell.task.parameters.get("Robot.MoveTo", {})),
                        name="MoveRobotToPose")
    return ReactiveSequence(cell.cell, [
        module.condition("Safety.SafetyOk"),
        Sequence("Task", [Retry(axis, 3, name="RetryAxis"), robot_bt]),
    ])


async def write_task_parameters(module: Module, cell: CellSpec) -> None:
    """Write the cell file's fixed parameters to the skills' ParameterSets before the task runs,
    so that the devices' conditions (e.g. the robot's AtTarget) judge the task's real targets."""
    from asyncua import ua

    for key, params in cell.task.parameters.items():
        for pname, value in params.items():
            conn, nid = module.resolve(f"{key}.{pname}")
            number = isinstance(value, float | int) and not isinstance(value, bool)
            await conn.write(nid, ua.Variant(float(value), ua.VariantType.Double) if number else ua.Variant(value))
    if cell.task.parameters:
        await asyncio.sleep(0.05)  # the conditions that read them are re-published by subscription


async def planned_tree(module: Module, cell: CellSpec) -> tuple[Node, dict[str, Any]]:
    """The cell's task composed by backchaining from its goals (DESIGN section 8)."""
    from .client.planning import ModuleFactory, module_library
    from .planning import Planner

    factory = ModuleFactory(module, dataflow=cell.task.dataflow, parameters=cell.task.parameters)
    planner = Planner(module_library(module, factory), factory, cell.task.goals, name=cell.cell)
    return planner.build(), factory.blackboard()


class _Changes:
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


class _Recorder:
    """Counts completed skills, and times the first stop after an emergency stop, from the
    device servers' transitions (the server side, where the halt really lands)."""

    def __init__(self, stats: dict[str, float]) -> None:
        self.completed: Counter[str] = Counter()
        self.stats = stats  # the fault injector writes "tripped_at" (perf_counter) into it
        self.stopped_after_trip: float | None = None

    def listen(self, device: DeviceServer) -> None:
        def heard(skill: Any, transition: Transition) -> None:
            if transition.target is State.COMPLETED:
                self.completed[f"{device.name}.{skill.name}"] += 1
            if (transition.target is State.STOPPING and "tripped_at" in self.stats
                    and self.stopped_after_trip is None):
                self.stopped_after_trip = time.perf_counter()

        device.transition_listeners.append(heard)


def _prepare(specs: list[DeviceSpec], options: DemoOptions) -> list[DeviceSpec]:
    out = []
    for spec in specs:
        spec = spec.model_copy(deep=True)
        if "speed" in spec.sim or spec.driver in ("linear_axis", "robot_arm"):
            spec.sim["speed"] = 1.0 if options.realtime else "max"
        if options.gui and spec.driver == "robot_arm":  # pybullet shows one window per process
            spec.sim["gui"] = True
        out.append(spec)
    return out


async def _operator(module: Module, changes: _Changes, options: DemoOptions, say: Callable[[str], None]) -> None:
    """Answer the HMI's request: the simulated operator, or the person at the prompt."""
    hmi = module.devices["HMI"]
    waiting = hmi.state["Waiting"]
    while True:
        await changes.wait()
        if not waiting.current:
            continue
        if options.interactive:
            loop = asyncio.get_running_loop()
            while True:
                text = await loop.run_in_executor(None, input, "axis target position in m (0..1): ")
                try:
                    await hmi.call("ConfirmPosition", float(text))
                    break
                except Exception as exc:  # refused by the server: say why and ask again
                    say(f"refused: {exc}")
        else:
            await asyncio.sleep(0.05)
            say(f"operator enters {options.operator_target} m")
            await hmi.call("ConfirmPosition", options.operator_target)
        while waiting.current:
            await changes.wait()


async def _fault_injector(module: Module, changes: _Changes, options: DemoOptions, say: Callable[[str], None],
                          stats: dict[str, float]) -> None:
    """Inject one drive fault halfway through the first axis move; trip the e-stop if asked."""
    axis = module.devices["Axis"]
    position, moving = axis.state["Position"], axis.state["Moving"]
    halfway = options.operator_target / 2
    injected = not options.fault
    while True:
        await changes.wait()
        if not moving.current:
            continue
        pos = float(position.current or 0.0)
        target = axis.skills["MoveAbsolute"].parameters["Target"].current  # the operator's answer (--web)
        if isinstance(target, float) and target > 0:
            halfway = target / 2
        if not injected and pos >= halfway:
            injected = True
            stats["injected"] += 1
            say(f"injecting a drive fault at {pos:.3f} m")
            await axis.call("InjectFault")
        if options.emergency_stop_at is not None and pos >= options.emergency_stop_at:
            options.emergency_stop_at = None
            say(f"EMERGENCY STOP at {pos:.3f} m")
            stats["tripped_at"] = time.perf_counter()
            await module.devices["Safety"].call("TriggerEmergencyStop")


def _device_lines(module: Module) -> list[str]:
    def v(dev: str, var: str) -> Any:
        info = module.devices[dev].state.get(var)
        return None if info is None else info.current

    def f(x: Any) -> str:
        return f"{x:.3f}" if isinstance(x, float) else str(x)

    tcp = [v("Robot", "TcpX"), v("Robot", "TcpY"), v("Robot", "TcpZ")]
    return [
        f"Safety  estop={v('Safety', 'EmergencyStop')} acknowledged={v('Safety', 'Acknowledged')}",
        f"Axis    position={f(v('Axis', 'Position'))} m velocity={f(v('Axis', 'Velocity'))} m/s "
        f"powered={v('Axis', 'PoweredOn')} error={v('Axis', 'Error')} ({v('Axis', 'ErrorText') or 'none'})",
        "Robot   tcp=[" + ", ".join(f(c) for c in tcp) + "] m",
        f"HMI     waiting={v('HMI', 'Waiting')} position={f(v('HMI', 'Position'))} m",
    ]


async def _live_view(module: Module, tree: Node, say: Callable[[str], None]) -> None:
    tty = sys.stdout.isatty()
    last = ""
    while True:
        frame = render_text(tree) + "\n" + "\n".join(_device_lines(module))
        if tty:
            say("\x1b[2J\x1b[H" + frame)
            await asyncio.sleep(0.25)
        else:
            shape = render_text(tree)
            if shape != last:
                say(frame + "\n")
                last = shape
            await asyncio.sleep(0.5)


@dataclass
class TaskOutcome:
    result: Any
    final: dict[str, Any]
    files: list[str]


async def run_cell_task(endpoints: list[str], cell: CellSpec, options: DemoOptions,
                        stats: dict[str, float] | None = None, *, simulate_operator: bool = True,
                        inject_faults: bool = True) -> TaskOutcome:
    """Connect to the cell's running devices and run its task (the orchestrator's side)."""
    say = options.print
    stats = stats if stats is not None else {"injected": 0.0}
    async with Module.connect(endpoints, name=cell.cell, security=options.security) as module:
        await write_task_parameters(module, cell)
        if options.planner and cell.task.goals:
            tree, blackboard = await planned_tree(module, cell)
        else:
            tree, blackboard = paper_tree(module, cell), {"axis_target": -1.0}
        operator_changes, fault_changes = _Changes(module), _Changes(module)
        helpers = []
        dashboard = await options.web.start(module) if options.web is not None else None
        if dashboard is not None:
            dashboard.show(tree)
            say(f"dashboard at {dashboard.url}")
            simulate_operator = False  # the operator answers on the page
        if simulate_operator or options.interactive:
            helpers.append(asyncio.create_task(_operator(module, operator_changes, options, say), name="operator"))
        if inject_faults:
            helpers.append(asyncio.create_task(_fault_injector(module, fault_changes, options, say, stats),
                                               name="faults"))
        if options.live:
            helpers.append(asyncio.create_task(_live_view(module, tree, say), name="live view"))
        try:
            try:
                result = await module.run(tree, blackboard=blackboard, timeout=options.timeout,
                                          grace=options.grace, adopt=True)
            finally:
                for h in helpers:
                    h.cancel()
                await asyncio.gather(*helpers, return_exceptions=True)
                operator_changes.close()
                fault_changes.close()
            if dashboard is not None and options.web is not None and options.web.linger_s:
                say(f"{result}; the dashboard stays at {dashboard.url} (Ctrl-C ends)")
                await options.web.linger()
        finally:
            if dashboard is not None:
                await dashboard.stop()
        say(render_text(tree))
        say("\n".join(_device_lines(module)))
        final = {
            "axis position": f"{module.devices['Axis'].state['Position'].current:.4f} m",
            "robot tcp": "[" + ", ".join(
                f"{module.devices['Robot'].state[k].current:.4f}" for k in ("TcpX", "TcpY", "TcpZ")) + "] m",
        }
        files = _write_outputs(tree, result, options)
    return TaskOutcome(result, final, files)


def _trust_one_another(servers: list[DeviceServer]) -> SecurityConfig:
    """Secure mode for a cell in one process: its applications trust one another, and the
    orchestrator gets an Engineer account with a fresh random password (DESIGN section 10)."""
    config = SecurityConfig(secure=True, user="demo-orchestrator", password=secrets.token_urlsafe(16))
    trust = TrustList(config.trust_folder)
    for server in servers:
        trust.add(server.host.security.own_dir(server.name) / "own" / "cert.der")
    own = ensure_certificate(config.own_dir("orchestrator"), "urn:opcua-skills:orchestrator", client=True)
    trust.add(own.cert)
    assert config.user is not None and config.password is not None
    UserStore(config.users_path).add(config.user, config.password, Role.ENGINEER)
    return config


async def run_demo(options: DemoOptions | None = None) -> DemoSummary:
    """Start the cell, run its task, stop everything, and return the summary."""
    options = options or DemoOptions()
    say = options.print
    cell, specs = load_cell(options.cell)
    specs = _prepare(specs, options)
    secure = options.secure or cell.secure
    servers = [DeviceServer(spec, security=SecurityConfig(secure=secure)) for spec in specs]
    stats: dict[str, float] = {"injected": 0.0}
    recorder = _Recorder(stats)
    wall0 = time.perf_counter()
    started: list[DeviceServer] = []
    try:
        for server in servers:
            await server.start()
            started.append(server)
            recorder.listen(server)
            say(f"{server.name:<7} serving at {server.endpoint}")
        if secure:
            identity = _trust_one_another(servers)
            options = replace(options, security=identity)
            say(f"secure mode: the orchestrator logs in as {identity.user} (Engineer)")
        clocks = {s.name: s.clock for s in servers}
        sim0 = {n: c.now() for n, c in clocks.items()}
        axis_server = next(s for s in servers if s.name == "Axis")
        max_velocity = [0.0]
        axis_server.state.listen(
            lambda names: max_velocity.__setitem__(0, max(max_velocity[0], abs(axis_server.state["Velocity"])))
            if "Velocity" in names else None)
        outcome = await run_cell_task([s.endpoint for s in servers], cell, options, stats)
        simulated = max(c.now() - sim0[n] for n, c in clocks.items())
        result, final, files = outcome.result, outcome.final, outcome.files
        injected = int(stats["injected"])
        recovered = recorder.completed.get("Axis.Reset", 0) if injected else 0
        reaction = (None if recorder.stopped_after_trip is None
                    else (recorder.stopped_after_trip - stats["tripped_at"]) * 1000.0)
        return DemoSummary(
            outcome=result.status.name, failure_reason=result.failure_reason, simulated_s=simulated,
            wall_s=time.perf_counter() - wall0, skills_run=dict(recorder.completed),
            faults_injected=injected, faults_recovered=min(recovered, injected), estop_reaction_ms=reaction,
            final=final, max_axis_velocity=max_velocity[0], files=files)
    finally:
        for server in reversed(started):
            with contextlib.suppress(Exception):
                await server.stop()


def _write_outputs(tree: Node, result: Any, options: DemoOptions) -> list[str]:
    from .bt.xml import dump_xml

    out = options.output
    out.mkdir(parents=True, exist_ok=True)
    files = []
    dot = out / "demo-tree.dot"
    dot.write_text(render_dot(tree), encoding="utf-8")
    files.append(str(dot))
    try:
        xml = out / "demo-tree.xml"
        xml.write_text(dump_xml(tree), encoding="utf-8")
        files.append(str(xml))
    except Exception as exc:  # a node type without an XML model: say so, keep the rest
        options.print(f"could not write the tree as XML: {exc}")
    if options.trace is not None:
        with options.trace.open("w", encoding="utf-8") as fh:
            for entry in result.trace:
                row = dataclasses.asdict(entry) if dataclasses.is_dataclass(entry) and not isinstance(entry, type) \
                    else entry
                fh.write(json.dumps(row, default=str) + "\n")
        files.append(str(options.trace))
    return files


def main(options: DemoOptions) -> int:
    summary = asyncio.run(run_demo(options))
    options.print("\n" + summary.text())
    return 0 if summary.ok else 1

