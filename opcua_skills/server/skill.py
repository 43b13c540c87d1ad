"""One skill on a device server: its state machine, its own Skill_BT, and its nodes.

``SkillRuntime`` is the contract of docs/wire-contract.md in code: every command is checked against
the state table, every argument against its parameter, preconditions before anything moves;
a refused call returns its status and changes nothing. ``Start`` returns at once and the skill
runs ``skill_bt(pre, inv, post, F_skill)`` as a task, ticked when a value its conditions read
changes (``values_changed``, from the device), when F_skill finishes, or when a command
(Halt, Hold, Unhold) arrives - never by a timer.

A skill knows its device only as a :class:`SkillHost` (the device's state, driver and clock, its
journal, and where to publish); every transition is journalled, published and announced by
the skill itself, in that order.
"""

from __future__ import annotations

import asyncio
import contextlib
import functools
import logging
from collections.abc import Callable, Mapping
from datetime import UTC, datetime
from typing import Any, Protocol

from asyncua import ua
from asyncua.server.event_generator import EventGenerator

from ..bt.core import AsyncAction, Condition, Node, Status
from ..bt.skill import skill_bt
from ..codec import (
    BAD_CONDITION_NOT_SATISFIED,
    ArgumentsRefused,
    Refusal,
    SkillNodes,
    check_arguments,
    check_variant,
    variant,
)
from ..conditions import CompiledExpression
from ..drivers.base import DeviceState, Driver, SkillClock, SkillContext, SkillFailure, SkillFunction
from ..model import SkillSpec
from ..security.server import current_caller
from ..statemachine import (
    COMMAND_TABLE,
    METHOD_COMMANDS,
    Command,
    SkillStateMachine,
    State,
    Transition,
    command_enable,
)
from .journal import Journal
from .publishing import events_watched
from .typemodel import state_node_id, transition_node_id
from .valuewriter import ValueSlot

__all__ = ["SkillHost", "SkillRuntime"]

log = logging.getLogger(__name__)

#: SkillTransitionEventType's fields as the event generator's ``add_property`` registers them
_EVENT_FIELD_TYPES = {
    "FromState": ua.VariantType.LocalizedText, "FromState/Id": ua.VariantType.NodeId,
    "ToState": ua.VariantType.LocalizedText, "ToState/Id": ua.VariantType.NodeId,
    "Transition": ua.VariantType.LocalizedText, "Transition/Id": ua.VariantType.NodeId,
    "FromStateCur": ua.VariantType.UInt32, "ToStateCur": ua.VariantType.UInt32,
    "SkillName": ua.VariantType.String, "IntermediateResult": ua.VariantType.String,
}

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


class SkillHost(Protocol):
    """What a skill needs of its device (``DeviceServer`` implements it)."""

    @property
    def name(self) -> str: ...
    @property
    def state(self) -> DeviceState: ...
    @property
    def driver(self) -> Driver: ...
    @property
    def clock(self) -> SkillClock: ...
    @property
    def conditions(self) -> Mapping[str, CompiledExpression]: ...
    @property
    def journal(self) -> Journal | None: ...
    @property
    def types_idx(self) -> int: ...
    @property
    def halt_timeout(self) -> float:
        """How long a halted F_skill may take to confirm."""

    async def write_many(self, writes: list[tuple[ua.NodeId, ua.Variant]], now: datetime) -> None:
        """Publish values that changed since they were last written."""

    def value_slot(self, nid: ua.NodeId, attr: ua.AttributeIds = ua.AttributeIds.Value) -> ValueSlot:
        """Where ``write_slots`` writes ``nid``'s ``attr`` (kept by the caller for the next writes)."""

    async def write_slots(self, writes: list[tuple[ValueSlot, ua.Variant]], now: datetime | None) -> None:
        """Publish values that changed since they were last written (``now``: their SourceTimestamp)."""

    async def latch(self, values: Mapping[str, Any]) -> None:
        """Set device values (``<Skill>.<Parameter>`` keys) and publish them before returning."""

    def refused(self, refusal: Refusal, skill_refusal: ua.NodeId | None) -> ua.StatusCode:
        """Record a refusal in the device's LastRefusal (and in ``skill_refusal``, a skill's own)."""

    async def transition_done(self, skill: SkillRuntime, transition: Transition) -> None:
        """A transition was journalled and published: what follows from it on the device
        (its MachineryItemState) is published before this returns; then the device's listeners hear it."""


class SkillRuntime:
    """A skill's behaviour on its device; methods and CommandOp writes land here."""

    def __init__(self, host: SkillHost, name: str, spec: SkillSpec, nodes: SkillNodes) -> None:
        self.host = host
        self.name = name
        self.spec = spec
        self.nodes = nodes
        self.sm = SkillStateMachine()
        self.result = "None"
        self.failure_reason = ""
        self.last_results: dict[str, Any] = {}
        self.halt_timeout = host.halt_timeout
        #: SkillTransitionEventType generators: the skill's own and the Server object's
        self.event_generators: list[EventGenerator] = []
        self.also_reported_by: list[ua.NodeId] = []  # notifiers above the skill (the Server object)
        self._written: set[str] = set()  # parameters a client wrote (a required one counts as given)
        self._lock = asyncio.Lock()
        self._task: asyncio.Task[None] | None = None
        self._ctx: SkillContext | None = None
        self._wake = asyncio.Event()
        self._tree: Node | None = None  # built on the first Start (_begin_run)
        self._current_run: tuple[SkillFunction, SkillContext, dict[str, Any]]  # what F_skill runs
        self._stop_cause: str | None = None
        self._conditions = host.conditions
        #: the device values this skill's conditions read: only their changes wake its tree
        self.reads: frozenset[str] = frozenset().union(
            *(self._conditions[c].names for c in (*spec.pre, *spec.inv, *spec.post)))
        self._published: State | None = None  # the state last published (_write_state)
        self._plans: dict[tuple[State | None, State], tuple[list[tuple[ValueSlot, ua.Variant]], ...]] = {}
        self._part10_variants: dict[str, list[tuple[ValueSlot, ua.Variant]]] = {}
        self._event_fields: dict[Transition, dict[str, Any]] = {}

    # -- state -------------------------------------------------------------------------------

    @property
    def state(self) -> State:
        return self.sm.state

    def parameter_values(self) -> dict[str, Any]:
        values = self.host.state.values
        return {p: values[f"{self.name}.{p}"] for p in self.spec.parameters}

    def values_changed(self, names: frozenset[str]) -> None:
        """Device values changed: tick soon if the skill runs and its conditions read one of them."""
        if self._task is not None and not names.isdisjoint(self.reads):
            self._wake.set()

    async def halt(self) -> None:
        """The device is stopping: Stop the skill if it runs (``cancel`` follows)."""
        if self.state.is_active and self.sm.allows(Command.STOP):
            await self.command(Command.STOP)

    async def cancel(self) -> None:
        """Cancel the skill's task (the device is stopping) and wait for it."""
        task = self._task
        if task is not None and not task.done():
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)

    async def publish_initial(self) -> None:
        await self._write_state(None)

    # -- commands ----------------------------------------------------------------------------

    async def call(self, method: str, args: list[ua.Variant]) -> ua.CallMethodResult:
        """A method call from a client (Part 10 name); returns the result for the caller."""
        command = METHOD_COMMANDS[method]
        if command is not Command.START and args:
            try:
                check_arguments({}, args, f"{self.name}.{method}")
            except ArgumentsRefused as refusal:
                return self._refuse(refusal)
        return await self._run(command, args)

    async def command(self, command: Command, args: list[ua.Variant] | None = None) -> ua.StatusCode:
        """Execute a command (method or CommandOp); refusals change nothing."""
        return (await self._run(command, args or [])).StatusCode

    async def _run(self, command: Command, args: list[ua.Variant]) -> ua.CallMethodResult:
        async with self._lock:
            if not self.sm.allows(command):
                return self._refuse(Refusal(ua.StatusCodes.BadInvalidState,
                                            f"{command.label} is not allowed in state {self.state.label}"))
            try:
                if command is Command.START:
                    await self._start(args)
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
                return self._refuse(refusal)
        return ua.CallMethodResult(InputArgumentResults=[ua.StatusCode(ua.StatusCodes.Good) for _ in args])

    def _refuse(self, refusal: Refusal) -> ua.CallMethodResult:
        """Answer a refused call: the result for the caller, the reason in LastRefusal."""
        log.info("%s.%s: refused (%s): %s", self.host.name, self.name, refusal.status_code.name, refusal.reason)
        self.host.refused(refusal, self.nodes.last_refusal)
        if isinstance(refusal, ArgumentsRefused):
            return refusal.call_result()
        return ua.CallMethodResult(StatusCode=refusal.status_code)

    def resolve_arguments(self, args: list[ua.Variant]) -> dict[str, Any]:
        """Start's arguments in ParameterSet order; omitted or Null ones keep the current value.

        A required parameter neither sent nor written before is BadArgumentsMissing."""
        values = self.parameter_values()
        values.update(check_arguments(self.spec.parameters, args, f"{self.name}.Start", optional=True))
        for name, p in self.spec.parameters.items():
            if p.unset is not None and values[name] == p.unset:
                continue
            if p.required and values[name] == p.default and name not in self._written:
                raise ArgumentsRefused(ua.StatusCodes.BadArgumentsMissing, f"parameter {name} is required",
                                       [ua.StatusCode(ua.StatusCodes.Good) for _ in args])
        return values

    def _holds(self, names: list[str], env: Mapping[str, Any]) -> str | None:
        """The first of ``names`` that is false in ``env``, or None if all hold."""
        for cname in names:
            if not self._conditions[cname].truth(env):
                return cname
        return None

    async def _start(self, args: list[ua.Variant]) -> None:
        params = self.resolve_arguments(args)
        latched = {f"{self.name}.{k}": v for k, v in params.items()}
        state = self.host.state
        before = {k: state.get(k) for k in latched}
        # into the state first, so that what a driver derives from them (a deviation from the
        # target, say) is current when the conditions are judged; a refusal puts them back
        state.update(latched)
        already = bool(self.spec.post) and self._holds(self.spec.post, state.values) is None
        if not already:
            failed = self._holds(self.spec.pre, state.values)
            if failed is not None:
                state.update(before)
                raise Refusal(BAD_CONDITION_NOT_SATISFIED, f"precondition {failed} is false")
        await self.host.latch(latched)
        self.result, self.failure_reason = "None", ""
        await self._move(self.sm.command(Command.START))
        if already:
            await self._move(self.sm.complete())  # Execute
            await self._move(self.sm.complete())  # Completing
            self.result = "Success"
            await self._move(self.sm.complete())  # Completed
            return
        self._stop_cause = None
        ctx = self._ctx = SkillContext(self.name, params, self.host.state, self.host.clock)
        tree, outcome = self._begin_run(ctx)
        # Execute and the first tick (which starts F_skill) before Start returns: one loop turn
        # less until F_skill runs; the rest of the run is the task's
        await self._move(self.sm.complete())  # Execute
        self._wake.clear()
        try:
            first: Status | Exception = tree.tick()
        except Exception as exc:  # handled by the task, as any later tick's
            first = exc
        self._task = asyncio.create_task(self._execute(tree, outcome, ctx, first),
                                         name=f"{self.host.name}.{self.name}")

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
        values = self.host.state.values
        return Condition(lambda: expr.truth(values), name=cname)

    def build_tree(self) -> Node:
        """The skill's operational model ``skill_bt(C_pre, C_inv, C_post, F_skill)``; F_skill runs
        the run that ``_begin_run`` started last (taken when it starts, so an earlier run's
        F_skill that ends late still writes its own outcome)."""

        async def f_skill() -> bool:
            fn, ctx, outcome = self._current_run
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
        return tree

    def _begin_run(self, ctx: SkillContext) -> tuple[Node, dict[str, Any]]:
        """The tree for a run of ``ctx`` and the dict its outcome lands in: the tree is built on
        the first run, and reset (statuses, failure and halt reasons) for every later one."""
        tree = self._tree
        if tree is None:
            tree = self._tree = self.build_tree()
            install_wake(tree, self._wake.set)
        else:
            tree.reset()
            for node in tree.iterate():
                node.failure_reason, node.last_halt_timed_out, node.last_halt_reason = "", False, ""
        outcome: dict[str, Any] = {}
        self._current_run = (self.host.driver.skill_function(self.name), ctx, outcome)
        return tree, outcome

    async def _execute(self, tree: Node, outcome: dict[str, Any], ctx: SkillContext,
                       first: Status | Exception) -> None:
        """Tick the skill's tree until it ends, under the skill's lock, only when woken; ``first``
        is what the first tick (made by Start) returned or raised.

        Not ``bt.Runner``: a Runner also ticks every ``period``, outside any lock, and knows no
        Held (a tree kept RUNNING but not ticked); a halt here publishes Stopping/Aborting first
        and waits for the confirmation until a deadline (the halt timeout is checked when polled).
        """
        try:
            if isinstance(first, Exception):
                raise first
            status = first
            while True:
                if status is Status.RUNNING:
                    await self._wake.wait()
                    self._wake.clear()
                async with self._lock:
                    if self._stop_cause is not None:
                        await self._halt_tree(tree)
                        self.result = self._stop_cause
                        await self._move(self.sm.complete())
                        return
                    if status is Status.RUNNING and not ctx.held:
                        status = tree.tick()
                    if status is not Status.RUNNING:
                        await self._finish(tree, status, outcome, ctx)
                        return
        except Exception as exc:  # a bug in a driver must not leave the skill running
            log.exception("%s.%s: execution failed", self.host.name, self.name)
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
                results = self.host.driver.final_results(self.name, ctx) or {}
            try:
                await self._write_results(results)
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
        """Journal the transition, then publish it, then announce it (its events, the listeners)."""
        self._journal(transition)
        journal = self.host.journal
        if journal is not None and transition.target.is_final:
            await journal.commit()  # a final state is on the disk before anyone can see it
        await self._write_state(transition)
        await self._fire_event(transition)
        await self.host.transition_done(self, transition)

    def _journal(self, transition: Transition) -> None:
        """The transition's journal line, written before it is published (a final one synced by ``_move``)."""
        journal = self.host.journal
        if journal is None:
            return
        extra: dict[str, Any] = {}
        target = transition.target.label
        if transition.cause == Command.START.label:
            extra["parameters"] = self.parameter_values()
        caller = current_caller()
        if caller is not None and transition.cause in _COMMAND_LABELS:
            extra["user"] = caller  # who commanded it (a client's user name, or "anonymous")
        if transition.target.is_final:
            extra["result"] = self.result
            extra["failure_reason"] = self.failure_reason
            if target == "Completed" and self.last_results:
                extra["results"] = self.last_results
        journal.transition(self.name, transition.source.label, target, transition.cause, sync=False, **extra)

    def _transition_event_fields(self, transition: Transition) -> dict[str, Any]:
        """A transition's SkillTransitionEventType fields but IntermediateResult, made once per transition."""
        fields = self._event_fields.get(transition)
        if fields is None:
            types = self.host.types_idx
            source, target = transition.source, transition.target
            fields = self._event_fields[transition] = {
                "SourceNode": self.nodes.root,
                "SourceName": f"{self.host.name}.{self.name}",
                "Message": ua.LocalizedText(f"{self.host.name}.{self.name}: {transition.name}"),
                "Severity": 100,
                "FromState": ua.LocalizedText(source.label),
                "FromState/Id": state_node_id(types, source),
                "ToState": ua.LocalizedText(target.label),
                "ToState/Id": state_node_id(types, target),
                "Transition": ua.LocalizedText(transition.name),
                "Transition/Id": transition_node_id(types, source, target),
                "FromStateCur": int(source),
                "ToStateCur": int(target),
                "SkillName": self.name,
            }
        return fields

    async def _fire_event(self, transition: Transition) -> None:
        """Fire SkillTransitionEventType from the skill; the notifiers above it (``also_reported_by``,
        the Server object) report the same occurrence: one EventId, one Time. Not built while no
        subscription of the server monitors events (it would reach no one)."""
        if not self.event_generators or not events_watched(self.event_generators[0].isession.subscription_service):
            return
        fields = self._transition_event_fields(transition)
        for gen in self.event_generators:
            ev = gen.event
            ev.data_types.update(_EVENT_FIELD_TYPES)  # what add_property would register
            vars(ev).update(fields)
            ev.IntermediateResult = self.result
            await gen.trigger()
            source = ev.emitting_node
            try:
                for notifier in self.also_reported_by:
                    ev.emitting_node = notifier
                    await gen.isession.subscription_service.trigger_event(ev)
            finally:
                ev.emitting_node = source

    def _state_plan(self, before: State | None, after: State) -> tuple[list[tuple[ValueSlot, ua.Variant]], ...]:
        """What publishing ``after`` writes when ``before`` was published last, made once per pair:
        the state variables (harmonized, MTP, CommandEn; Part 10's state) whose value differs, and
        the methods' Executable and UserExecutable that differ (all of them from None)."""
        plan = self._plans.get((before, after))
        if plan is None:
            n, types = self.nodes, self.host.types_idx
            nodes = (n.command_en, n.exec_state, n.exec_state_id, n.exec_state_number, n.state_cur, n.current_state,
                     n.current_state_id, n.current_state_number)
            old = _state_variants(types, before) if before is not None else (None,) * len(nodes)
            state = [(self.host.value_slot(nid), value) for nid, value, was in
                     zip(nodes, _state_variants(types, after), old, strict=True) if was is None or was != value]
            allowed_before = dict(_methods_allowed(before)) if before is not None else {}
            methods = [(self.nodes.methods[m], _BOOLEANS[allowed]) for m, allowed in _methods_allowed(after)
                       if allowed_before.get(m) is not allowed]
            executable = [(self.host.value_slot(nid, attr), value) for attr in _EXECUTABLE_ATTRIBUTES
                          for nid, value in methods]
            plan = self._plans[(before, after)] = (state, executable)
        return plan

    def _last_transition_writes(self, part10: str) -> list[tuple[ValueSlot, ua.Variant]]:
        """LastTransition's writes for a Part 10 transition, but its TransitionTime, made once per transition."""
        writes = self._part10_variants.get(part10)
        if writes is None:
            n, slot = self.nodes, self.host.value_slot
            number, nid = PART10_TRANSITION_NUMBERS[part10]
            writes = self._part10_variants[part10] = [
                (slot(n.last_transition), ua.Variant(ua.LocalizedText(part10), ua.VariantType.LocalizedText)),
                (slot(n.last_transition_id), ua.Variant(ua.NodeId(nid), ua.VariantType.NodeId)),
                (slot(n.last_transition_number), ua.Variant(number, ua.VariantType.UInt32)),
            ]
        return writes

    async def _write_state(self, transition: Transition | None) -> None:
        slot = self.host.value_slot
        now = datetime.now(UTC)
        published = self.state
        state, executable = self._state_plan(self._published, published)
        # Result and FailureReason first: a client that reacts to the state finds them current
        writes = [(slot(self.nodes.result), _string_variant(self.result)),
                  (slot(self.nodes.failure_reason), _string_variant(self.failure_reason)), *state]
        part10 = None if transition is None else transition.part10_name
        if part10 in PART10_TRANSITION_NUMBERS:
            writes += self._last_transition_writes(part10)
            writes.append((slot(self.nodes.last_transition_time), ua.Variant(now, ua.VariantType.DateTime)))
        await self.host.write_slots(writes, now)
        if executable:
            await self.host.write_slots(executable, None)
        self._published = published

    def accept_parameter_write(self, name: str, value: ua.Variant) -> Any:
        """A client writes ParameterSet/<name>: return the checked value (now written) or raise Refusal."""
        if self.state.is_active:
            raise Refusal(ua.StatusCodes.BadInvalidState,
                          f"{self.name}.{name} cannot be written while the skill is {self.state.label}")
        checked = check_variant(self.spec.parameters[name], value, f"{self.name}.{name}")
        self._written.add(name)
        return checked

    async def _write_results(self, results: Mapping[str, Any]) -> None:
        """Publish F_skill's results into FinalResultData; a result the skill does not declare is refused."""
        writes = []
        for name, value in results.items():
            spec = self.spec.results.get(name)
            if spec is None:
                raise Refusal(ua.StatusCodes.BadInvalidArgument, f"unknown result {name!r}")
            checked = check_variant(spec, variant(spec, value), f"{self.name} result {name}")
            writes.append((self.nodes.results[name], variant(spec, checked)))
        self.last_results = dict(results)
        await self.host.write_many(writes, datetime.now(UTC))



#: the causes a client commands; a transition the skill makes itself (StateComplete, Fail) names no
#: user, though its task runs in the context of the Start call that made it
_COMMAND_LABELS = frozenset(command.label for command in Command)
_EXECUTABLE_ATTRIBUTES = (ua.AttributeIds.Executable, ua.AttributeIds.UserExecutable)
_BOOLEANS = {True: ua.Variant(True, ua.VariantType.Boolean), False: ua.Variant(False, ua.VariantType.Boolean)}


@functools.lru_cache(maxsize=256)
def _string_variant(text: str) -> ua.Variant:
    """A String Variant, made once per text (results and failure reasons repeat; nothing changes a
    Variant in place)."""
    return ua.Variant(text, ua.VariantType.String)


@functools.cache
def _methods_allowed(state: State) -> tuple[tuple[str, bool], ...]:
    """Which of the skill's methods can be called in ``state`` (their Executable)."""
    return tuple((method, (state, command) in COMMAND_TABLE) for method, command in METHOD_COMMANDS.items())


def install_wake(tree: Node, wake: Callable[[], None]) -> None:
    """Let the tree's asynchronous leaves wake the tick loop when they finish."""
    tree.set_wake(wake)


def tree_failure_reason(tree: Node) -> str:
    return str(getattr(tree, "failure_reason", "") or "")


@functools.cache
def _state_variants(types_idx: int, state: State) -> tuple[ua.Variant, ...]:
    """The values ``SkillRuntime._state_plan`` writes for ``state``: one set shared by every skill
    (nothing changes a Variant in place)."""
    part10 = state.part10
    return (ua.Variant(command_enable(state), ua.VariantType.UInt32),
            ua.Variant(ua.LocalizedText(state.label), ua.VariantType.LocalizedText),
            ua.Variant(state_node_id(types_idx, state), ua.VariantType.NodeId),
            ua.Variant(int(state), ua.VariantType.UInt32),
            ua.Variant(int(state), ua.VariantType.UInt32),
            ua.Variant(ua.LocalizedText(part10.label), ua.VariantType.LocalizedText),
            ua.Variant(ua.NodeId(part10.value), ua.VariantType.NodeId),
            ua.Variant(part10.number, ua.VariantType.UInt32))
