"""One skill on a device server: its state machine, its own Skill_BT, and its nodes.

``SkillRuntime`` is the contract of docs/wire-contract.md in code: every command is checked against
the state table, every argument against its parameter, preconditions before anything moves;
a refused call returns its status and changes nothing. ``Start`` returns at once and the skill
runs ``skill_bt(pre, inv, post, F_skill)`` as a task, ticked when a value its conditions read
changes (``values_changed``, from the device), when F_skill finishes, or when a command
(Halt, Hold, Unhold) arrives - never by a timer.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

from asyncua import ua

from ..bt.core import AsyncAction, Condition, Node, Status
from ..bt.skill import skill_bt
from ..codec import BAD_CONDITION_NOT_SATISFIED, Refusal, SkillNodes, check_variant, variant
from ..conditions import CompiledExpression
from ..drivers.base import SkillContext, SkillFailure
from ..model import SkillSpec
from ..statemachine import (
    METHOD_COMMANDS,
    Command,
    Part10,
    SkillStateMachine,
    State,
    Transition,
    command_enable,
)
from .typemodel import state_node_id, transition_node_id

if TYPE_CHECKING:
    from .device import DeviceServer

__all__ = ["SkillRuntime"]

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
        self.halt_timeout = float(device.spec.options.get("halt_timeout", 5.0))
        self._lock = asyncio.Lock()
        self._task: asyncio.Task[None] | None = None
        self._ctx: SkillContext | None = None
        self._wake = asyncio.Event()
        self._stop_cause: str | None = None
        self._conditions: dict[str, CompiledExpression] = device.conditions
        #: the device values this skill's conditions read: only their changes wake its tree
        self.reads: frozenset[str] = frozenset().union(
            *(self._conditions[c].names for c in (*spec.pre, *spec.inv, *spec.post)))
        self._executable: dict[str, bool] = {}
        self._state_variants: dict[State, list[tuple[ua.NodeId, ua.Variant]]] = {}

    # -- state -------------------------------------------------------------------------------

    @property
    def state(self) -> State:
        return self.sm.state

    def parameter_values(self) -> dict[str, Any]:
        values = self.device.state.values
        return {p: values[f"{self.name}.{p}"] for p in self.spec.parameters}

    def values_changed(self, names: frozenset[str]) -> None:
        """Device values changed: tick soon if the skill runs and its conditions read one of them."""
        if self._task is not None and not names.isdisjoint(self.reads):
            self._wake.set()

    async def cancel(self) -> None:
        """Cancel the skill's task (the device is stopping) and wait for it."""
        task = self._task
        if task is not None and not task.done():
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)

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
                await self._wake.wait()
        except Exception as exc:  # a bug in a driver must not leave the skill running
            log.exception("%s.%s: execution failed", self.device.name, self.name)
            async with self._lock:
                if self.sm.state in (State.STARTING, State.EXECUTE, State.UNHOLDING, State.COMPLETING):
                    self.result, self.failure_reason = "Failure", f"internal error: {exc}"
                    await self._move(self.sm.fail())
                    await self._move(self.sm.complete())
        finally:
            self._ctx = None

    async def _halt_tree(self, tree: Node) -> None:
        """Halt the tree and wait until the action confirms (bounded by the nodes' halt_timeout)."""
        tree.halt()
        deadline = asyncio.get_running_loop().time() + self.halt_timeout
        while tree.is_halting and not tree.poll_halt():
            # the action's confirmation wakes us (request_tick); the deadline is halt_timeout's
            self._wake.clear()
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self._wake.wait(), max(0.0, deadline - asyncio.get_running_loop().time()))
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

    def _state_writes(self, state: State) -> list[tuple[ua.NodeId, ua.Variant]]:
        """The writes that publish ``state`` (harmonized, MTP, CommandEn), made once per state."""
        writes = self._state_variants.get(state)
        if writes is None:
            n = self.nodes
            writes = self._state_variants[state] = [
                (n.command_en, ua.Variant(command_enable(state), ua.VariantType.UInt32)),
                (n.exec_state, ua.Variant(ua.LocalizedText(state.label), ua.VariantType.LocalizedText)),
                (n.exec_state_id, ua.Variant(state_node_id(self.device.types_idx, state), ua.VariantType.NodeId)),
                (n.exec_state_number, ua.Variant(int(state), ua.VariantType.UInt32)),
                (n.state_cur, ua.Variant(int(state), ua.VariantType.UInt32)),
            ]
        return writes

    def _part10_writes(self, part10: Part10) -> list[tuple[ua.NodeId, ua.Variant]]:
        n = self.nodes
        return [
            (n.current_state, ua.Variant(ua.LocalizedText(part10.label), ua.VariantType.LocalizedText)),
            (n.current_state_id, ua.Variant(ua.NodeId(part10.value), ua.VariantType.NodeId)),
            (n.current_state_number, ua.Variant(part10.number, ua.VariantType.UInt32)),
        ]

    async def _write_state(self, transition: Transition | None) -> None:
        n = self.nodes
        state = self.state
        now = datetime.now(UTC)
        # Result and FailureReason first: a client that reacts to the state finds them current
        writes: list[tuple[ua.NodeId, ua.Variant]] = [
            (n.result, ua.Variant(self.result, ua.VariantType.String)),
            (n.failure_reason, ua.Variant(self.failure_reason, ua.VariantType.String)),
            *self._state_writes(state),
        ]
        part10 = None if transition is None else transition.part10_name
        if transition is None or part10 is not None:
            writes += self._part10_writes(state.part10)
        if part10 in PART10_TRANSITION_NUMBERS:
            number, nid = PART10_TRANSITION_NUMBERS[part10]
            writes += [
                (n.last_transition, ua.Variant(ua.LocalizedText(part10), ua.VariantType.LocalizedText)),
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
