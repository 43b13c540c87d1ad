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
import os
import secrets
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Iterator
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
from .bt.blackboard import Blackboard
from .bt.render import render_text
from .checks import checked_cell
from .client import Module
from .client.cell import CellOutcome, CellRunOptions, Changes, run_tree, task_tree, write_task_parameters
from .model import CellSpec, DeviceSpec
from .process import run_until_signalled
from .security.config import SecurityConfig
from .security.pki import TrustList, ensure_certificate
from .security.roles import Role
from .security.users import UserStore
from .server import DeviceServer
from .statemachine import State, Transition

if TYPE_CHECKING:
    from .web.serve import WebOptions

__all__ = ["DemoOptions", "DemoSummary", "paper_tree", "run_cell_task", "run_demo"]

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
    timeout: float | None = 120.0
    """Halt the task and fail after this many seconds (None: no limit)."""
    operator_timeout: float | None = None
    """Cancel an operator request nobody answered within this many seconds (None: wait)."""
    emergency_stop_at: float | None = None
    """Trip the emergency stop when the axis passes this position (tests, and the curious)."""
    web: WebOptions | None = None
    """Serve the dashboard beside the module; the operator then answers on the page."""
    groot2: int | None = None
    """Serve the live tree to Groot2 on this port and the next (0: ports the OS picks)."""
    btlog: Path | None = None
    """Record the run as a BehaviorTree.CPP ``.btlog`` file for Groot2's replay."""
    print: Callable[[str], None] = print
    secure: bool = False  # secure mode for every device; the demo trusts its own applications
    security: SecurityConfig | None = None  # the orchestrator's settings (run_cell_task)
    state_dir: str | None = None
    """Secure mode's state root; None: $OPCUA_SKILLS_STATE_DIR if set, else a temporary folder."""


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


async def _fault_injector(module: Module, options: DemoOptions, say: Callable[[str], None],
                          stats: dict[str, float]) -> None:
    """Inject one drive fault halfway through the first axis move; trip the e-stop if asked."""
    halfway = options.operator_target / 2
    injected = not options.fault
    emergency_stop_at = options.emergency_stop_at
    changes = Changes(module)
    try:
        await _inject(module, changes, say, stats, halfway, injected, emergency_stop_at)
    finally:
        changes.close()


async def _inject(module: Module, changes: Changes, say: Callable[[str], None], stats: dict[str, float],
                  halfway: float, injected: bool, emergency_stop_at: float | None) -> None:
    axis = module.devices["Axis"]
    position, moving = axis.state["Position"], axis.state["Moving"]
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
        if emergency_stop_at is not None and pos >= emergency_stop_at:
            emergency_stop_at = None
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


async def run_cell_task(endpoints: list[str], cell: CellSpec, options: DemoOptions,
                        stats: dict[str, float] | None = None, stop: asyncio.Event | None = None) -> CellOutcome:
    """The paper's task on the cell's running devices: the cell runner, plus the paper's
    simulated operator, fault injector and status lines."""
    stats = stats if stats is not None else {"injected": 0.0}
    operator = options.web is None and not options.interactive
    if options.web is not None and options.web.cell is None:
        options.web.cell = options.cell  # the dashboard's picture: the cell's device files and places
    run_options = CellRunOptions(
        operator_value=options.operator_target if operator else None, interactive=options.interactive,
        operator_timeout=options.operator_timeout, timeout=options.timeout, live=options.live,
        output=options.output, stem="demo-tree", say=options.print, security=options.security, web=options.web,
        status_lines=_device_lines, stop=stop, groot2=options.groot2, btlog=options.btlog,
        helpers=[lambda module: _fault_injector(module, options, options.print, stats)])
    async with Module.connect(endpoints, name=cell.cell, security=options.security) as module:
        await write_task_parameters(module, cell)
        if options.planner and cell.task.goals:
            tree, blackboard = task_tree(module, cell, options.cell)
        else:
            tree, blackboard = paper_tree(module, cell), Blackboard({"axis_target": -1.0})
        outcome = await run_tree(module, tree, blackboard, run_options)
    options.print(render_text(outcome.tree) + "\n" + "\n".join(outcome.final))
    if options.trace is not None and outcome.result is not None:
        with options.trace.open("w", encoding="utf-8") as fh:
            for entry in outcome.result.trace:
                fh.write(json.dumps(dataclasses.asdict(entry), default=str) + "\n")
        outcome.files.append(str(options.trace))
    return outcome


def _trust_one_another(servers: list[DeviceServer]) -> SecurityConfig:
    """Secure mode for a cell in one process: its applications trust one another, and the
    orchestrator gets an Engineer account with a fresh random password (README: Secure mode)."""
    config = SecurityConfig(secure=True, user="demo-orchestrator", password=secrets.token_urlsafe(16))
    trust = TrustList(config.trust_folder)
    for server in servers:
        trust.add(server.host.security.own_dir(server.name) / "own" / "cert.der")
    own = ensure_certificate(config.own_dir("orchestrator"), "urn:opcua-skills:orchestrator", client=True)
    trust.add(own.cert)
    assert config.user is not None and config.password is not None
    UserStore(config.users_path).add(config.user, config.password, Role.ENGINEER)
    return config


@contextlib.contextmanager
def _state_folder(options: DemoOptions, secure: bool) -> Iterator[None]:
    """Secure mode keeps its users and certificates in ``options.state_dir``, the state root
    the environment names, or else a temporary folder removed afterwards (not the user's own)."""
    chosen = options.state_dir or os.environ.get("OPCUA_SKILLS_STATE_DIR")
    if not secure or (chosen and not options.state_dir):
        yield
        return
    before = os.environ.get("OPCUA_SKILLS_STATE_DIR")
    with contextlib.ExitStack() as stack:
        folder = options.state_dir or stack.enter_context(tempfile.TemporaryDirectory(prefix="opcua-skills-demo-"))
        os.environ["OPCUA_SKILLS_STATE_DIR"] = str(folder)
        try:
            yield
        finally:
            if before is None:
                os.environ.pop("OPCUA_SKILLS_STATE_DIR", None)
            else:
                os.environ["OPCUA_SKILLS_STATE_DIR"] = before


async def run_demo(options: DemoOptions | None = None, stop: asyncio.Event | None = None) -> DemoSummary:
    """Start the cell, run its task, stop everything, and return the summary (``stop``: halt
    the task when it is set; the summary's outcome is then INTERRUPTED)."""
    options = options or DemoOptions()
    cell, specs = checked_cell(options.cell)
    with _state_folder(options, options.secure or cell.secure):
        return await _run_demo(options, cell, _prepare(specs, options), stop)


async def _run_demo(options: DemoOptions, cell: CellSpec, specs: list[DeviceSpec],
                    stop: asyncio.Event | None) -> DemoSummary:
    say = options.print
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
            say(f"secure mode: the orchestrator logs in as {identity.user} (Engineer); state in "
                f"{os.environ.get('OPCUA_SKILLS_STATE_DIR')}")
        clocks = {s.name: s.clock for s in servers}
        sim0 = {n: c.now() for n, c in clocks.items()}
        axis_server = next(s for s in servers if s.name == "Axis")
        max_velocity = [0.0]
        axis_server.state.listen(
            lambda names: max_velocity.__setitem__(0, max(max_velocity[0], abs(axis_server.state["Velocity"])))
            if "Velocity" in names else None)
        outcome = await run_cell_task([s.endpoint for s in servers], cell, options, stats, stop)
        simulated = max(c.now() - sim0[n] for n, c in clocks.items())
        injected = int(stats["injected"])
        recovered = recorder.completed.get("Axis.Reset", 0) if injected else 0
        reaction = (None if recorder.stopped_after_trip is None
                    else (recorder.stopped_after_trip - stats["tripped_at"]) * 1000.0)
        result = outcome.result
        return DemoSummary(
            outcome=result.status.name if result is not None else "INTERRUPTED",
            failure_reason=result.failure_reason if result is not None else outcome.text(),
            simulated_s=simulated, wall_s=time.perf_counter() - wall0, skills_run=dict(recorder.completed),
            faults_injected=injected, faults_recovered=min(recovered, injected), estop_reaction_ms=reaction,
            final=_final(servers), max_axis_velocity=max_velocity[0], files=outcome.files)
    finally:
        for server in reversed(started):
            with contextlib.suppress(Exception):
                await server.stop()


def _final(servers: list[DeviceServer]) -> dict[str, str]:
    by_name = {s.name: s.state for s in servers}
    tcp = ", ".join(f"{by_name['Robot'][k]:.4f}" for k in ("TcpX", "TcpY", "TcpZ"))
    return {"axis position": f"{by_name['Axis']['Position']:.4f} m", "robot tcp": f"[{tcp}] m"}


def main(options: DemoOptions) -> int:
    """Run the demo until it ends or Ctrl-C (then: halted, an "interrupted" summary, exit 130)."""
    async def run(stop: asyncio.Event) -> int:
        summary = await run_demo(options, stop)
        options.print("\n" + summary.text())
        return 130 if summary.outcome == "INTERRUPTED" else 0 if summary.ok else 1

    return asyncio.run(run_until_signalled(run))
