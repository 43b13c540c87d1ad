"""One skill on a device server: its state machine, its own Skill_BT, and its nodes.

``SkillRuntime`` is the contract of DESIGN section 4 in code: every command is checked against
the state table, every argument against its parameter, preconditions before anything moves;
a refused call returns its status and changes nothing. ``Start`` returns at once and the skill
runs ``skill_bt(pre, inv, post, F_skill)`` as a task, ticked whenever a value it reads changes
(and at least every ``period``), so the invariant is checked at the device's rate.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from asyncua import ua

from ..bt.core import AsyncAction, Condition, Node, Status
from ..bt.skill import skill_bt
from ..conditions import CompiledExpression
from ..drivers.base import SkillContext, SkillFailure
from ..model import SkillSpec
from ..statemachine import METHOD_COMMANDS, Command, SkillStateMachine, State, Transition
from .typemodel import state_node_id, transition_node_id
from .values import BAD_CONDITION_NOT_SATISFIED, Refusal, check_variant, variant

if TYPE_CHECKING:
    from .device import DeviceServer

__all__ = ["SkillNodes", "SkillRuntime"]

log = logging.getLogger(__name__)

PART10_TRANSITION_NUMBERS = {
    "HaltedToReady": (1, ua.ObjectIds.ProgramStateMachineType_HaltedToReady),
    "ReadyToRunning": (2, ua.ObjectIds.ProgramStateMachineType_ReadyToRunning),
    "RunningToHalted": (3, ua.ObjectIds.ProgramStateMachineType_RunningToHalted),
    "RunningToReady": (4, ua.ObjectIds.ProgramStateMachineType_RunningToReady),
    "RunningToSuspended": (5, ua.ObjectIds.ProgramStateMachineType_RunningToSuspended),
    "SuspendedToRunning": (6, ua.ObjectIds.ProgramStateMachineType_SuspendedToRunning),
    "SuspendedToHalted": (7, ua.ObjectIds.ProgramStateMachineType_SuspendedToHalted),
    "SuspendedToReady": (8, ua.ObjectIds.ProgramStateMachineType_SuspendedToReady),
    "ReadyToHalted": (9, ua.ObjectIds.ProgramStateMachineType_ReadyToHalted),
}


@dataclass
class SkillNodes:
    """NodeIds of one skill instance (found under its string NodeId root)."""

    root: ua.NodeId
    current_state: ua.NodeId
    current_state_id: ua.NodeId
    current_state_number: ua.NodeId
    last_transition: ua.NodeId
    last_transition_id: ua.NodeId
    last_transition_number: ua.NodeId
    last_transition_time: ua.NodeId
    exec_state: ua.NodeId
    exec_state_id: ua.NodeId
    exec_state_number: ua.NodeId
    state_cur: ua.NodeId
    command_en: ua.NodeId
    command_op: ua.NodeId
    result: ua.NodeId
    failure_reason: ua.NodeId
    last_refusal: ua.NodeId
    methods: dict[str, ua.NodeId] = field(default_factory=dict)
    parameters: dict[str, ua.NodeId] = field(default_factory=dict)
    results: dict[str, ua.NodeId] = field(default_factory=dict)

    @classmethod
    def under(cls, root: ua.NodeId) -> SkillNodes:
        s, ns = str(root.Identifier), root.NamespaceIndex

        def n(path: str) -> ua.NodeId:
            return ua.NodeId(f"{s}.{path}", ns)

        return cls(
            root=root,
            current_state=n("CurrentState"), current_state_id=n("CurrentState.Id"),
            current_state_number=n("CurrentState.Number"),
            last_transition=n("LastTransition"), last_transition_id=n("LastTransition.Id"),
            last_transition_number=n("LastTransition.Number"),
            last_transition_time=n("LastTransition.TransitionTime"),
            exec_state=n("ExecutionState.CurrentState"), exec_state_id=n("ExecutionState.CurrentState.Id"),
            exec_state_number=n("ExecutionState.CurrentState.Number"),
            state_cur=n("StateCur"), command_en=n("CommandEn"), command_op=n("CommandOp"),
            result=n("Result"), failure_reason=n("FailureReason"), last_refusal=n("LastRefusal"),
            methods={m: n(m) for m in METHOD_COMMANDS},
        )  # fmt: skip


class SkillRuntime:
    """A skill's behaviour on its device; methods and CommandOp writes land here."""

    def __init__(self, device: DeviceServer, name: str, spec: SkillSpec, nodes: SkillNodes) -> None:
        self.device = device
        self.name = name
        self.spec = spec
        self.nodes = nodes
        self.sm = SkillStateMachine()
        self.result = "None"
        self.failure_reason = ""
        self.last_results: dict[str, Any] = {}
        self.period = float(device.spec.options.get("tick_period", 0.05))
        self.halt_timeout = float(device.spec.options.get("halt_timeout", 5.0))
        self._lock = asyncio.Lock()
        self._task: asyncio.Task[None] | None = None
        self._ctx: SkillContext | None = None
        self._wake = asyncio.Event()
        self._stop_cause: str | None = None
        self._conditions: dict[str, CompiledExpression] = device.conditions
        self._executable: dict[str, bool] = {}

    # -- state -------------------------------------------------------------------------------

    @property
    def state(self) -> State:
        return self.sm.state

    def parameter_values(self) -> dict[str, Any]:
        values = self.device.state.values
        return {p: values[f"{self.name}.{p}"] for p in self.spec.parameters}

    def wake(self) -> None:
        """A value the skill's tree reads has changed: tick soon."""
        self._wake.set()

    async def publish_initial(self) -> None:
        await self._write_state(None)

    # -- commands ----------------------------------------------------------------------------

    async def call(self, method: str, args: list[ua.Variant]) -> ua.StatusCode:
        """A method call from a client (Part 10 name); returns the status for the caller."""
        command = METHOD_COMMANDS[method]
        if command is not Command.START and args:
            return self._refuse(ua.StatusCodes.BadInvalidArgument, f"{method} takes no arguments")
        return await self.command(command, args)

    async def command(self, command: Command, args: list[ua.Variant] | None = None) -> ua.StatusCode:
        """Execute a command (method or CommandOp); refusals change nothing."""
        async with self._lock:
            if not self.sm.allows(command):
                return self._refuse(ua.StatusCodes.BadInvalidState,
                                    f"{command.label} is not allowed in state {self.state.label}")
            try:
                if command is Command.START:
                    await self._start(args or [])
                elif command in (Command.STOP, Command.ABORT):
                    await self._stop(command)
                elif command is Command.HOLD:
                    await self._move(self.sm.command(command))
                    if self._ctx is not None:
                        self._ctx.hold()
                    await self._move(self.sm.complete())
                elif command is Command.UNHOLD:
                    await self._move(self.sm.command(command))
                    if self._ctx is not None:
                        self._ctx.unhold()
                    await self._move(self.sm.complete())
                    self._wake.set()
                elif command is Command.RESET:
                    await self._move(self.sm.command(command))
                    self.result, self.failure_reason = "None", ""
                    await self._move(self.sm.complete())
            except Refusal as refusal:
                return self._refuse(refusal.status, refusal.reason)
        return ua.StatusCode(ua.StatusCodes.Good)

    def _refuse(self, status: int, reason: str) -> ua.StatusCode:
        """Answer a refused call: the status for the caller, the reason in LastRefusal."""
        code = ua.StatusCode(status)
        log.info("%s.%s: refused (%s): %s", self.device.name, self.name, code.name, reason)
        self.device.refused(self, f"{code.name}: {reason}")
        return code

    def resolve_arguments(self, args: list[ua.Variant]) -> dict[str, Any]:
        """Start's arguments in ParameterSet order; omitted or Null ones keep the current value."""
        names = list(self.spec.parameters)
        if len(args) > len(names):
            raise Refusal(ua.StatusCodes.BadInvalidArgument,
                          f"{self.name}.Start takes at most {len(names)} arguments, got {len(args)}")
        values = self.parameter_values()
        for name, arg in zip(names, args, strict=False):
            if arg.VariantType == ua.VariantType.Null or arg.Value is None:
                continue
            values[name] = check_variant(self.spec.parameters[name], arg, f"{self.name}.{name}")
        for name, p in self.spec.parameters.items():
            if p.unset is not None and values[name] == p.unset:
                continue
            if p.required and values[name] == p.default and name not in self._written:
                raise Refusal(ua.StatusCodes.BadInvalidArgument, f"parameter {name} is required")
        return values

    @property
    def _written(self) -> set[str]:
        return self.device.written_parameters.setdefault(self.name, set())

    def _env(self, params: Mapping[str, Any]) -> dict[str, Any]:
        env = dict(self.device.state.values)
        env.update({f"{self.name}.{k}": v for k, v in params.items()})
        return env

    def _holds(self, names: list[str], env: Mapping[str, Any]) -> str | None:
        """The first of ``names`` that is false in ``env``, or None if all hold."""
        for cname in names:
            if not self._conditions[cname].truth(env):
                return cname
        return None

    async def _start(self, args: list[ua.Variant]) -> None:
        params = self.resolve_arguments(args)
        env = self._env(params)
        already = bool(self.spec.post) and self._holds(self.spec.post, env) is None
        if not already:
            failed = self._holds(self.spec.pre, env)
            if failed is not None:
                raise Refusal(BAD_CONDITION_NOT_SATISFIED, f"precondition {failed} is false")
        await self.device.latch_parameters(self, params)
        self.result, self.failure_reason = "None", ""
        await self._move(self.sm.command(Command.START))
        if already:
            await self._move(self.sm.complete())  # Execute
            await self._move(self.sm.complete())  # Completing
            self.result = "Success"
            await self._move(self.sm.complete())  # Completed
            return
        self._stop_cause = None
        self._ctx = SkillContext(self.name, params, self.device.state, self.device.clock)
        self._task = asyncio.create_task(self._execute(self._ctx), name=f"{self.device.name}.{self.name}")

    async def _stop(self, command: Command) -> None:
        await self._move(self.sm.command(command))
        self._stop_cause = "Halted" if command is Command.STOP else "Aborted"
        if self._ctx is not None:
            self._ctx.unhold()
        if self._task is None or self._task.done():
            self.result = self._stop_cause
            await self._move(self.sm.complete())
        else:
            self._wake.set()

    # -- execution ---------------------------------------------------------------------------

    def _condition_node(self, cname: str) -> Node:
        expr = self._conditions[cname]
        values = self.device.state.values
        return Condition(lambda: expr.truth(values), name=cname)

    def build_tree(self, ctx: SkillContext) -> tuple[Node, Callable[[], dict[str, Any]]]:
        """The skill's operational model: ``skill_bt(C_pre, C_inv, C_post, F_skill)``."""
        fn = self.device.driver.skill_function(self.name)
        outcome: dict[str, Any] = {}

        async def f_skill() -> bool:
            try:
                results = await fn(ctx)
            except SkillFailure as exc:
                outcome["reason"] = str(exc) or f"{self.name} failed"
                return False
            outcome["results"] = dict(results or {})
            return True

        action = AsyncAction(f_skill, name=self.name, halt_timeout=self.halt_timeout)
        tree = skill_bt(
            [self._condition_node(c) for c in self.spec.pre],
            [self._condition_node(c) for c in self.spec.inv],
            [self._condition_node(c) for c in self.spec.post],
            action,
            name=f"{self.name}_BT",
        )
        tree.setup()
        return tree, lambda: outcome

    async def _execute(self, ctx: SkillContext) -> None:
        tree, outcome = self.build_tree(ctx)
        install_wake(tree, self._wake.set)
        unlisten = self.device.state.listen(lambda _names: self._wake.set())
        try:
            async with self._lock:
                if self.state is State.STARTING:
                    await self._move(self.sm.complete())  # Execute
            status = Status.RUNNING
            while True:
                async with self._lock:
                    if self._stop_cause is not None:
                        await self._halt_tree(tree)
                        self.result = self._stop_cause
                        await self._move(self.sm.complete())
                        return
                    if not ctx.held:
                        status = tree.tick()
                    if status is not Status.RUNNING:
                        await self._finish(tree, status, outcome(), ctx)
                        return
                self._wake.clear()
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(self._wake.wait(), self.period)
        except Exception as exc:  # a bug in a driver must not leave the skill running
            log.exception("%s.%s: execution failed", self.device.name, self.name)
            async with self._lock:
                if self.sm.state in (State.STARTING, State.EXECUTE, State.UNHOLDING, State.COMPLETING):
                    self.result, self.failure_reason = "Failure", f"internal error: {exc}"
                    await self._move(self.sm.fail())
                    await self._move(self.sm.complete())
        finally:
            unlisten()
            self._ctx = None

    async def _halt_tree(self, tree: Node) -> None:
        """Halt the tree and wait until the action confirms (bounded by the nodes' halt_timeout)."""
        tree.halt()
        while tree.is_halting and not tree.poll_halt():
            self._wake.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._wake.wait(), 0.01)
        timed_out = [n.last_halt_reason for n in tree.iterate() if n.last_halt_timed_out]
        if timed_out:
            self.failure_reason = timed_out[0]

    async def _finish(self, tree: Node, status: Status, outcome: Mapping[str, Any], ctx: SkillContext) -> None:
        if status is Status.SUCCESS:
            await self._move(self.sm.complete())  # Completing
            results = outcome.get("results")
            if results is None:  # halted by its postcondition: ask the driver
                results = self.device.driver.final_results(self.name, ctx) or {}
            try:
                await self.device.write_results(self, results)
            except Refusal as bad:
                self.result, self.failure_reason = "Failure", f"driver returned a bad result: {bad.reason}"
                await self._move(self.sm.fail())
                await self._move(self.sm.complete())
                return
            self.result = "Success"
            await self._move(self.sm.complete())  # Completed
        else:
            self.result = "Failure"
            self.failure_reason = outcome.get("reason") or tree_failure_reason(tree) or f"{self.name} failed"
            await self._move(self.sm.fail())  # Stopping
            await self._halt_tree(tree)
            await self._move(self.sm.complete())  # Stopped

    # -- publishing --------------------------------------------------------------------------

    async def _move(self, transition: Transition) -> None:
        self.device.journal_transition(self, transition)
        await self._write_state(transition)
        await self.device.transition_happened(self, transition)

    async def _write_state(self, transition: Transition | None) -> None:
        n = self.nodes
        state = self.state
        p10 = state.part10
        types = self.device.types_idx
        now = datetime.now(UTC)
        # Result and FailureReason first: a client that reacts to the state finds them current
        writes: list[tuple[ua.NodeId, ua.Variant]] = [
            (n.result, ua.Variant(self.result, ua.VariantType.String)),
            (n.failure_reason, ua.Variant(self.failure_reason, ua.VariantType.String)),
            (n.command_en, ua.Variant(self.sm.command_enable, ua.VariantType.UInt32)),
            (n.exec_state, ua.Variant(ua.LocalizedText(state.label), ua.VariantType.LocalizedText)),
            (n.exec_state_id, ua.Variant(state_node_id(types, state), ua.VariantType.NodeId)),
            (n.exec_state_number, ua.Variant(int(state), ua.VariantType.UInt32)),
            (n.state_cur, ua.Variant(int(state), ua.VariantType.UInt32)),
        ]
        if transition is None or transition.part10_name is not None:
            writes += [
                (n.current_state, ua.Variant(ua.LocalizedText(p10.label), ua.VariantType.LocalizedText)),
                (n.current_state_id, ua.Variant(ua.NodeId(p10.value), ua.VariantType.NodeId)),
                (n.current_state_number, ua.Variant(p10.number, ua.VariantType.UInt32)),
            ]
        if transition is not None and transition.part10_name in PART10_TRANSITION_NUMBERS:
            number, nid = PART10_TRANSITION_NUMBERS[transition.part10_name]
            writes += [
                (n.last_transition, ua.Variant(ua.LocalizedText(transition.part10_name), ua.VariantType.LocalizedText)),
                (n.last_transition_id, ua.Variant(ua.NodeId(nid), ua.VariantType.NodeId)),
                (n.last_transition_number, ua.Variant(number, ua.VariantType.UInt32)),
                (n.last_transition_time, ua.Variant(now, ua.VariantType.DateTime)),
            ]
        await self.device.write_many(writes, now)
        await self._write_executable()

    async def _write_executable(self) -> None:
        for method, command in METHOD_COMMANDS.items():
            allowed = self.sm.allows(command)
            if self._executable.get(method) is allowed:
                continue
            self._executable[method] = allowed
            nid = self.nodes.methods[method]
            dv = ua.DataValue(ua.Variant(allowed, ua.VariantType.Boolean))
            await self.device.server.write_attribute_value(nid, dv, ua.AttributeIds.Executable)
            await self.device.server.write_attribute_value(nid, dv, ua.AttributeIds.UserExecutable)

    def transition_node(self, transition: Transition) -> ua.NodeId:
        return transition_node_id(self.device.types_idx, transition.source, transition.target)

    def check_parameter_write(self, name: str, value: ua.Variant) -> Any:
        """A client writes ParameterSet/<name>: return the checked value or raise Refusal."""
        if self.state.is_active:
            raise Refusal(ua.StatusCodes.BadInvalidState,
                          f"{self.name}.{name} cannot be written while the skill is {self.state.label}")
        return check_variant(self.spec.parameters[name], value, f"{self.name}.{name}")

    def result_variant(self, name: str, value: Any) -> ua.Variant:
        spec = self.spec.results[name]
        return variant(spec, check_variant(spec, variant(spec, value), f"{self.name} result {name}"))



def install_wake(tree: Node, wake: Callable[[], None]) -> None:
    """Let the tree's asynchronous leaves wake the tick loop when they finish."""
    tree.set_wake(wake)


def tree_failure_reason(tree: Node) -> str:
    return str(getattr(tree, "failure_reason", "") or "")
