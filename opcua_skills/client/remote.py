"""RemoteSkill and RemoteCondition: behavior-tree leaves over OPC UA (docs/wire-contract.md).

``RemoteSkill`` (one subclass per discovered skill, named ``<Device>.<Skill>``, with an input
port per parameter and an output port per result)::

    first tick   final state from an earlier run -> Reset; then Start(args from ports) -> RUNNING
                 (the call runs as a task; its completion wakes the runner)
    later ticks  state from the subscription cache, no round trip:
                 Starting..Held -> RUNNING; Completed -> SUCCESS (results to the output ports);
                 Stopped/Aborted -> FAILURE naming the device's active alarms (or, if it has
                 none, those raised elsewhere during the run), then the FailureReason
    adopted      the skill is already running (left by an earlier run of the orchestrator, or
                 resumed by its restarted server) with the parameters the ports ask for (a port
                 not set asks for any): no Start, the leaf follows that run to its end; running
                 with other parameters, or stopping: Halt, wait for the final state, Reset, Start
    refused      FAILURE "<Dev>.<Skill>.Start refused (<StatusCode>): <LastRefusal>", then the
                 device's active alarms
    lost         connection lost or server restarted (new connection generation) -> FAILURE
    halt         Halt, stay halting until the skill reports Stopped (bounded by halt_timeout),
                 then Reset; a halt that times out is reported in ``last_halt_reason``. No Halt
                 for a run that ended or is ending (Stopping, Aborting), nor, for up to
                 ``ends_by_itself_s``, for one its server ends itself (Completing, an invariant
                 false, every postcondition true: why a reactive parent halts it), so that the
                 orchestrator's routine halts are never refused

An input port that is not set (``contract.is_unset``: None, or the parameter's ``unset`` value)
sends a Null argument: the server keeps its ParameterSet value.

``RemoteCondition`` is SUCCESS while a condition variable (or an expression over other devices'
variables, ``Axis.Position > 0.2``) is true; FAILURE with the reason otherwise, also when a
value is unknown because its server is not connected; a false condition names the active
alarms of the devices it reads. Never RUNNING.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping
from datetime import UTC, datetime
from typing import Any, ClassVar

from asyncua import ua

from ..bt.blackboard import InputPort, OutputPort, Port
from ..bt.core import FAILURE, RUNNING, SUCCESS, Action, Condition, Status, judge
from ..codec import VARIANT_TYPES
from ..conditions import compile_expression
from ..contract import FINAL_STATES, State, is_unset, python_type
from .alarms import AlarmView
from .browse import ConditionHandle, SkillHandle
from .connection import Connection, ConnectionLost
from .monitor import SkillLive
from .view import ModuleView

__all__ = ["ADOPTABLE_STATES", "RemoteCondition", "RemoteSkill", "halt_and_reset", "remote_skill_class"]

log = logging.getLogger(__name__)



def _lost_reason(conn: Connection, what: str) -> str:
    extra = f": {conn.last_error}" if conn.last_error else ""
    return f"{what}: lost connection to {conn.name} ({conn.endpoint}){extra}"


class RemoteSkill(Action):
    """A skill on a device server as a BT action; see the module docstring for the contract.

    Build one with ``module.skill("Station.Move", Target=5.0)`` (or ``Target="{target}"``).
    """

    handle: ClassVar[SkillHandle]
    live: ClassVar[SkillLive]
    alarms: ClassVar[AlarmView | None] = None
    ports: ClassVar[tuple[Port, ...]] = ()
    #: how long a halt waits for a run the server ends by itself before it sends Halt anyway
    ends_by_itself_s: ClassVar[float] = 1.0

    def __init__(self, name: str | None = None, *, remap: Mapping[str, Any] | None = None,
                 halt_timeout: float | None = 5.0, **kw: Any) -> None:
        super().__init__(name or self.handle.qualified_name, remap=remap, halt_timeout=halt_timeout, **kw)
        self._gen = -1
        self._epoch0 = 0
        self._started = False
        self._error: str | None = None
        self._call: asyncio.Task[None] | None = None
        self._halter: asyncio.Task[None] | None = None
        #: perf_counter stamps of the current run: ticked, start_returned, running_seen, final_seen, done
        self.stamps: dict[str, float] = {}
        self.started_at = datetime.now(UTC)
        self.status_code = ""

    # -- hooks -------------------------------------------------------------------------------

    def on_start(self) -> Status:
        h = self.handle
        conn = h.connection
        self.stamps = {"ticked": time.perf_counter()}
        self.started_at = datetime.now(UTC)
        self.status_code = ""
        if not conn.connected:
            self.failure_reason = _lost_reason(conn, h.qualified_name)
            return FAILURE
        args = []
        same = True
        for pname, spec in h.spec.parameters.items():
            v = self.get_input(pname)
            if is_unset(spec, v):
                args.append(ua.Variant())
            else:
                args.append(ua.Variant(v, VARIANT_TYPES[spec.type], is_array=spec.length is not None))
                same = same and _equal(v, conn.values.get(h.nodes.parameters[pname]))
        self._gen = conn.generation
        self._error = None
        state = self.live.state
        if same and state in ADOPTABLE_STATES:
            log.info("%s: adopted, already %s", h.qualified_name, state.label)
            self.stamps["adopted"] = self.stamps["start_returned"] = self.stamps["ticked"]
            self._epoch0 = self.live.start_epoch - 1  # its Start is behind us
            self._started = True
            return RUNNING
        self._epoch0 = self.live.start_epoch
        self._started = False
        task = asyncio.get_running_loop().create_task(self._start(args), name=f"start {h.qualified_name}")
        self._call = task
        task.add_done_callback(self._call_done)
        return RUNNING

    def on_running(self) -> Status:
        h = self.handle
        conn = h.connection
        if self._error is not None:
            self.failure_reason = self._error
            return FAILURE
        if conn.generation != self._gen or not conn.connected:
            self._cancel_call()
            self.failure_reason = _lost_reason(conn, h.qualified_name)
            return FAILURE
        if not self._started:
            return RUNNING
        live = self.live
        state = live.state
        if live.start_epoch == self._epoch0 and not (state is not None and state.is_active):
            return RUNNING  # the notifications of our Start have not arrived yet
        if "running_seen" not in self.stamps:
            self.stamps["running_seen"] = time.perf_counter()
        if state is State.COMPLETED:
            self.stamps.setdefault("final_seen", live.final_seen_at or time.perf_counter())
            self._publish_results()
            self.stamps["done"] = time.perf_counter()
            return SUCCESS
        if state in (State.STOPPED, State.ABORTED):
            reason = conn.values.get(h.nodes.failure_reason) or ""
            result = conn.values.get(h.nodes.result) or state.label
            alarm = self.alarms.explain(h.device, self.started_at) if self.alarms is not None else ""
            if alarm:
                self.failure_reason = f"{h.qualified_name} {state.label.lower()}: {alarm}" + (
                    f" ({reason})" if reason else "")
            else:
                self.failure_reason = f"{h.qualified_name} {state.label.lower()}" + (
                    f": {reason}" if reason else f" (Result {result})")
            self.stamps["done"] = time.perf_counter()
            return FAILURE
        return RUNNING

    def _publish_results(self) -> None:
        """Write the skill's results (FinalResultData) to the connected output ports."""
        h = self.handle
        for rname, nid in h.nodes.results.items():
            value = h.connection.values.get(nid)
            if value is not None and self._bind is not None and rname in self._bind:
                self.set_output(rname, value)

    def on_halted(self) -> bool | None:
        conn = self.handle.connection
        if conn.generation != self._gen or not conn.connected:
            self._cancel_call()
            return True
        self._halter = asyncio.get_running_loop().create_task(self._halt(), name=f"halt {self.handle.qualified_name}")
        return False

    def on_halt_timeout(self) -> None:
        log.warning("%s: %s", self.handle.qualified_name, self.last_halt_reason or "halt timed out")
        if self._halter is not None:
            self._halter.cancel()
            self._halter = None
        self._cancel_call()

    # -- tasks -------------------------------------------------------------------------------

    def _call_done(self, task: asyncio.Task[None]) -> None:
        if not task.cancelled():
            task.exception()
        self.request_tick()

    def _cancel_call(self) -> None:
        if self._call is not None and not self._call.done():
            self._call.cancel()
        self._call = None

    async def _start(self, args: list[ua.Variant]) -> None:
        h = self.handle
        conn = h.connection
        nodes = h.nodes
        what = f"{h.qualified_name}.Start"
        try:
            if self.live.state is not None and self.live.state.is_active:
                await halt_and_reset(conn, self.live)
            elif self.live.state in FINAL_STATES:
                try:
                    await conn.call(nodes.root, nodes.methods["Reset"])
                except ua.UaStatusCodeError as exc:
                    # the cache lags: someone (e.g. the halt of a replaced subtree) reset it already
                    if exc.code != ua.StatusCodes.BadInvalidState:
                        raise
            await conn.call(nodes.root, nodes.methods["Start"], *args)
        except ua.UaStatusCodeError as exc:
            code = ua.StatusCode(exc.code)
            self.status_code = code.name
            refusal = ""
            with contextlib.suppress(Exception):
                refusal = str(await conn.read(nodes.last_refusal) or "")
            alarm = self.alarms.explain(h.device) if self.alarms is not None else ""
            self._error = f"{what} refused ({code.name})" + (f": {refusal.removeprefix(code.name + ': ')}"
                                                             if refusal else "") + (
                f"; active alarm: {alarm}" if alarm else "")
        except ConnectionLost as exc:
            self._error = f"{what}: {exc}"
        except (TimeoutError, OSError) as exc:
            self._error = f"{what}: {exc or type(exc).__name__}"
        else:
            self._started = True
            self.stamps["start_returned"] = time.perf_counter()

    def _needs_halt(self) -> bool:
        """Our run is still going on the server: not ended (a final state since our Start) and
        not ending already (Stopping, Aborting)."""
        state = self.live.state
        if self.live.start_epoch == self._epoch0:  # our Start's notifications have not arrived
            return state not in (State.STOPPING, State.ABORTING)
        return state not in FINAL_STATES and state not in (State.STOPPING, State.ABORTING)

    def _ends_by_itself(self) -> bool:
        """The server ends this run itself: it is completing, an invariant is false (the skill's
        own Skill_BT stops it) or every postcondition holds (it completes) - the reasons a
        reactive parent halts a leaf, seen by the server at the same moment."""
        if self.live.state is State.COMPLETING:
            return True
        conds = self.handle.conditions
        inv = [c.value for c in conds["inv"].values()]
        post = [c.value for c in conds["post"].values()]
        return any(v is False for v in inv) or (bool(post) and all(v is True for v in post))

    async def _final_within(self, seconds: float) -> bool:
        """Wait up to ``seconds`` for a final state (or the end of the connection)."""
        conn, live = self.handle.connection, self.live
        loop = asyncio.get_running_loop()
        deadline = loop.time() + seconds
        while conn.connected and conn.generation == self._gen and live.state not in FINAL_STATES:
            remaining = deadline - loop.time()
            if remaining <= 0:
                return False
            await live.changed(remaining)
        return True

    async def _halt(self) -> None:
        conn = self.handle.connection
        nodes = self.handle.nodes
        live = self.live
        try:
            if self._call is not None and not self._call.done():
                await asyncio.gather(self._call, return_exceptions=True)
            if self._started and conn.generation == self._gen:
                if self._needs_halt() and not (self._ends_by_itself()
                                               and await self._final_within(self.ends_by_itself_s)):
                    with contextlib.suppress(ua.UaStatusCodeError):
                        await conn.call(nodes.root, nodes.methods["Halt"])
                while conn.connected and conn.generation == self._gen and live.state not in FINAL_STATES:
                    await live.changed()
                if live.state is State.COMPLETED and live.start_epoch != self._epoch0:
                    # halted because the postcondition came true as the skill completed (the
                    # Fallback in Skill_BT): its results still belong to the tree
                    self._publish_results()
                if conn.connected and live.state in FINAL_STATES:
                    with contextlib.suppress(ua.UaStatusCodeError):
                        await conn.call(nodes.root, nodes.methods["Reset"])
        except ConnectionLost:
            pass
        finally:
            self._halter = None
        self.confirm_halted()


#: the states of a run a leaf may adopt (not its end: Stopping, Aborting)
ADOPTABLE_STATES = frozenset({State.STARTING, State.EXECUTE, State.COMPLETING, State.HOLDING, State.HELD,
                              State.UNHOLDING})


def _equal(wanted: Any, current: Any) -> bool:
    if isinstance(wanted, float) and isinstance(current, (int, float)):
        return math.isclose(wanted, current, rel_tol=1e-9, abs_tol=1e-12)
    if isinstance(wanted, (list, tuple)) and isinstance(current, (list, tuple)):
        return len(wanted) == len(current) and all(_equal(a, b) for a, b in zip(wanted, current, strict=True))
    return bool(wanted == current)


async def halt_and_reset(conn: Connection, live: SkillLive, timeout: float = 10.0) -> None:
    """Halt a running skill (unless it is stopping already), wait for its final state, Reset it.

    Raises TimeoutError when it does not end within ``timeout`` s."""
    nodes = live.handle.nodes
    if live.state not in (State.STOPPING, State.ABORTING):
        with contextlib.suppress(ua.UaStatusCodeError):
            await conn.call(nodes.root, nodes.methods["Halt"])
    async with asyncio.timeout(timeout):
        while live.state not in FINAL_STATES:
            if not conn.connected:
                raise ConnectionLost(f"lost connection to {conn.name} while halting {live.handle.qualified_name}")
            await live.changed(0.5)
    with contextlib.suppress(ua.UaStatusCodeError):  # someone reset it already
        await conn.call(nodes.root, nodes.methods["Reset"])


def remote_skill_class(handle: SkillHandle, live: SkillLive, alarms: AlarmView | None = None) -> type[RemoteSkill]:
    """A RemoteSkill subclass for one skill (named ``Device.Skill``): ports from its spec's
    parameters and results; a parameter port defaults to "not set"; ``alarms`` explain its failures."""
    ports: list[Port] = []
    for pname, spec in handle.spec.parameters.items():
        desc = spec.description + (f" [{spec.unit}]" if spec.unit else "")
        t = python_type(spec.type) if spec.length is None else list
        ports.append(InputPort(pname, t, None, desc))
    for rname, result in handle.spec.results.items():
        if rname not in handle.spec.parameters:
            ports.append(OutputPort(rname, python_type(result.type) if result.length is None else list,
                                    result.description))
    return type(handle.qualified_name, (RemoteSkill,), {"handle": handle, "live": live, "alarms": alarms, "ports": tuple(ports),
                                                        "__doc__": handle.description or RemoteSkill.__doc__})


class _CacheEnv(Mapping[str, Any]):
    """Expression names -> cached values; a missing value raises KeyError (the condition is false)."""

    def __init__(self, sources: Mapping[str, tuple[Connection, ua.NodeId]]) -> None:
        self.sources = sources

    def __getitem__(self, key: str) -> Any:
        conn, nid = self.sources[key]
        value = conn.values.get(nid)
        if value is None:
            raise KeyError(key)
        return value

    def __iter__(self) -> Iterator[str]:
        return iter(self.sources)

    def __len__(self) -> int:
        return len(self.sources)


class RemoteCondition(Condition):
    """A condition over a remote condition variable or an expression over remote variables.

    ``RemoteCondition(handle)`` or ``module.condition("Axis.Position > 0.2")``; names in an
    expression are ``Device.Variable`` (state variable or condition) or ``Device.Skill.Name``
    (parameter or result); the module subscribes them.
    """

    kind = "Condition"

    def __init__(self, source: ConditionHandle | str, module: ModuleView | None = None, name: str | None = None,
                 **kw: Any) -> None:
        self.sources: dict[str, tuple[Connection, ua.NodeId]] = {}
        self.expression: str
        if isinstance(source, ConditionHandle):
            assert source.connection is not None
            self.expression = source.qualified_name
            self.sources[source.qualified_name] = (source.connection, source.nodeid)
            self._eval: Callable[[Mapping[str, Any]], Any] = lambda env: env[source.qualified_name]
            default = source.qualified_name
        else:
            if module is None:
                raise ValueError("an expression condition needs the module that resolves its names")
            compiled = compile_expression(source)
            for n in sorted(compiled.names):
                self.sources[n] = module.resolve(n)
            self.expression = source
            self._eval = compiled
            default = source
        super().__init__(None, name if name is not None else default, **kw)
        self._alarms = module.alarms if module is not None else None
        self._devices = sorted({key.split(".", 1)[0] for key in self.sources})
        self._env = _CacheEnv(self.sources)
        for conn, nid in self.sources.values():
            conn.watch([nid])

    def evaluate(self) -> Status:
        status = judge(self, self._eval, self._env, self._missing)
        if status is FAILURE and self._alarms is not None:
            alarms = "; ".join(why for why in map(self._alarms.explain, self._devices) if why)
            if alarms:
                self.failure_reason += f" (active alarm: {alarms})"
        return status

    def _missing(self, key: str) -> str:
        src = self.sources.get(key)
        if src is not None and not src[0].connected:
            return _lost_reason(src[0], self.name)
        return f"{self.name}: {key} is unknown"
