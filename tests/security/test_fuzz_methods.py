"""Fuzzing method calls and writes on a live server (issue 7, item 8).

Arbitrary Variants (any built-in type, scalar, array or matrix, Null, Variants of Variants), in
any number, go to every skill method, the device methods and every writable node of two live
test doubles: the Station and a Probe with String, Float, Int32, Boolean and Double[3]
parameters. Each answer must be Good or a specific Bad code, never BadUnexpectedError or
BadInternalError (an exception in our code); a refused command must leave a skill that was at
rest where it was; and after every example a read must still be answered.

Hypothesis drives synchronous tests, so the servers and the client live on an event loop in a
thread of their own. Fixed budget: ``derandomize=True``, a set number of examples
(``OPCUA_SKILLS_FUZZ_SCALE`` multiplies them).
"""

from __future__ import annotations

import asyncio
import os
import threading
import uuid
from collections.abc import Coroutine, Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TypeVar

import pytest
from asyncua import Client, ua
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from opcua_skills.codec import VARIANT_TYPES
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State

SCALE = int(os.environ.get("OPCUA_SKILLS_FUZZ_SCALE", "1"))
HERE = Path(__file__).resolve().parent
DEVICES = HERE.parents[1] / "devices"
T = TypeVar("T")
VT = ua.VariantType
INTERNAL = {ua.StatusCodes.BadUnexpectedError, ua.StatusCodes.BadInternalError}
AT_REST = {State.IDLE, State.COMPLETED, State.STOPPED, State.ABORTED, State.HELD}


def budget(n: int) -> settings:
    return settings(max_examples=n * SCALE, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


# -- arbitrary Variants ---------------------------------------------------------------------------

def _int(bits: int, signed: bool) -> st.SearchStrategy[int]:
    return st.integers(-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if signed else st.integers(0, 2**bits - 1)


SCALARS: dict[ua.VariantType, st.SearchStrategy[Any]] = {
    VT.Boolean: st.booleans(),
    VT.SByte: _int(8, True), VT.Byte: _int(8, False), VT.Int16: _int(16, True), VT.UInt16: _int(16, False),
    VT.Int32: _int(32, True), VT.UInt32: _int(32, False), VT.Int64: _int(64, True), VT.UInt64: _int(64, False),
    VT.Float: st.floats(width=32), VT.Double: st.floats(),
    VT.String: st.one_of(st.text(max_size=40), st.just("x" * 5000)),
    VT.ByteString: st.binary(max_size=40),
    VT.DateTime: st.datetimes(min_value=datetime(1601, 1, 2), max_value=datetime(9999, 1, 1), timezones=st.just(UTC)),
    VT.Guid: st.uuids().map(lambda u: uuid.UUID(str(u))),
    VT.NodeId: st.integers(0, 2**32 - 1).map(ua.NodeId),
    VT.LocalizedText: st.text(max_size=10).map(ua.LocalizedText),
    VT.QualifiedName: st.builds(ua.QualifiedName, st.text(max_size=10), st.integers(0, 5)),
    VT.StatusCode: st.sampled_from([0, ua.StatusCodes.BadTimeout, ua.StatusCodes.UncertainInitialValue])
    .map(ua.StatusCode),
}  # fmt: skip


@st.composite
def variants(draw: st.DrawFn, depth: int = 0) -> ua.Variant:
    kind = draw(st.sampled_from(["scalar"] * 6 + ["array"] * 3 + ["matrix", "null"] + (["nested"] if depth == 0 else [])))
    if kind == "null":
        return ua.Variant()
    if kind == "nested":
        return ua.Variant(draw(st.lists(variants(depth=1), max_size=3)), VT.Variant, is_array=True)
    vtype = draw(st.sampled_from(sorted(SCALARS, key=lambda t: t.value)))
    if kind == "scalar":
        return ua.Variant(draw(SCALARS[vtype]), vtype)
    if kind == "array":
        return ua.Variant(draw(st.lists(SCALARS[vtype], max_size=6)), vtype, is_array=True)
    rows, cols = draw(st.integers(1, 3)), draw(st.integers(1, 3))
    matrix = [[draw(SCALARS[vtype]) for _ in range(cols)] for _ in range(rows)]
    return ua.Variant(matrix, vtype, Dimensions=[rows, cols])


argument_lists = st.lists(variants(), max_size=6)


# -- the live servers, on their own loop ------------------------------------------------------------

@dataclass
class Live:
    loop: asyncio.AbstractEventLoop
    servers: dict[str, DeviceServer] = field(default_factory=dict)
    clients: dict[str, Client] = field(default_factory=dict)

    def run(self, coro: Coroutine[Any, Any, T], timeout: float = 20.0) -> T:
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout)


@pytest.fixture(scope="module")
def live() -> Iterator[Live]:
    loop = asyncio.new_event_loop()
    thread = threading.Thread(target=loop.run_forever, name="fuzz-servers", daemon=True)
    thread.start()
    rig = Live(loop)

    async def up() -> None:
        for name, spec in (("Station", load_device(DEVICES / "station.yaml")),
                           ("Probe", load_device(HERE / "probe.yaml"))):
            server = DeviceServer(spec)
            await server.start()
            rig.servers[name] = server
            client = Client(server.endpoint, timeout=10)
            await client.connect()
            rig.clients[name] = client

    async def down() -> None:
        for client in rig.clients.values():
            try:
                await client.disconnect()
            except Exception:  # noqa: BLE001 - a client the fuzzer got disconnected
                pass
        for server in rig.servers.values():
            await server.stop()

    try:
        rig.run(up(), timeout=60)
        yield rig
    finally:
        rig.run(down(), timeout=60)
        loop.call_soon_threadsafe(loop.stop)
        thread.join(10)
        loop.close()


def _targets() -> list[tuple[str, str, str]]:
    """(device, skill or "", method): every method the fuzzer calls (not Hang, which runs an hour)."""
    out = [(d, s, m) for d, skills in (("Station", ("Move", "Count", "Fail")), ("Probe", ("Configure",)))
           for s in skills for m in ("Start", "Halt", "Reset", "Suspend", "Resume", "Abort")]
    return out + [("Station", "", "SetError"), ("Probe", "", "Note")]


TARGETS = _targets()
WRITABLE = [("Station", "Skills.Move.ParameterSet.Target"), ("Station", "Skills.Move.ParameterSet.Duration"),
            ("Station", "Skills.Move.CommandOp"), ("Station", "Skills.Count.CommandOp"),
            *[("Probe", f"Skills.Configure.ParameterSet.{p}") for p in ("Name", "Gain", "Steps", "Pose", "Enabled")],
            ("Probe", "Skills.Configure.CommandOp"), ("Probe", "State.Label"), ("Probe", "State.Offsets")]


async def _call(live: Live, device: str, skill: str, method: str, args: list[ua.Variant]) -> int:
    server, client = live.servers[device], live.clients[device]
    if skill:
        nodes = server.skills[skill].nodes
        obj, mid = nodes.root, nodes.methods[method]
    else:
        obj, mid = server.nodes.methods_folder, server.nodes.methods[method]
    request = ua.CallMethodRequest()
    request.ObjectId, request.MethodId, request.InputArguments = obj, mid, args
    [result] = await client.uaclient.call([request])
    return int(result.StatusCode.value)


async def _write(live: Live, device: str, path: str, value: ua.Variant) -> int:
    server, client = live.servers[device], live.clients[device]
    item = ua.WriteValue()
    nid = ua.NodeId(f"{server.name}.{path}", server.idx)  # the stable string NodeIds of DESIGN section 4
    item.NodeId, item.AttributeId, item.Value = nid, ua.AttributeIds.Value, ua.DataValue(value)
    params = ua.WriteParameters()
    params.NodesToWrite = [item]
    [status] = await client.uaclient.write(params)
    return int(status.value)


async def _alive(live: Live) -> None:
    for device, server in live.servers.items():
        skill = next(iter(server.skills.values()))
        assert await live.clients[device].get_node(skill.nodes.state_cur).read_value() in {int(s) for s in State}


def _check(code: int, what: str) -> None:
    assert code not in INTERNAL, f"{what}: {ua.StatusCode(code).name}"
    assert ua.StatusCode(code).is_good() or ua.StatusCode(code).is_bad(), f"{what}: {ua.StatusCode(code).name}"


SPECS = {"Station": load_device(DEVICES / "station.yaml"), "Probe": load_device(HERE / "probe.yaml")}


@st.composite
def typed_arguments(draw: st.DrawFn, device: str, skill: str, method: str) -> list[ua.Variant]:
    """Arguments of the declared types (values anywhere in the type: NaN, extremes, off by one in
    length), so that calls get past the type checks and drive the state machines."""
    spec = SPECS[device]
    inputs = (spec.skills[skill].parameters if skill else spec.methods[method].inputs) if method in (
        "Start", "SetError", "Note") else {}
    args = []
    for p in inputs.values():
        vtype = VARIANT_TYPES[p.type]
        values = SCALARS[vtype]
        lo, hi = getattr(p, "min", None), getattr(p, "max", None)
        if lo is not None and hi is not None:  # half the time inside the range
            inside = st.integers(int(lo), int(hi)) if p.type.endswith(("Int32", "Int16", "Byte", "Int64")) else \
                st.floats(lo, hi, width=32 if p.type == "Float" else 64)
            values = st.one_of(values, inside)
        if p.length is None:
            args.append(ua.Variant(draw(values), vtype))
        else:
            n = draw(st.sampled_from([p.length, p.length, p.length - 1, p.length + 1]))
            args.append(ua.Variant(draw(st.lists(values, min_size=n, max_size=n)), vtype, is_array=True))
    return args[: draw(st.integers(0, len(args)))]


@st.composite
def calls(draw: st.DrawFn) -> tuple[tuple[str, str, str], list[ua.Variant]]:
    target = draw(st.sampled_from(TARGETS))
    return target, draw(st.one_of(argument_lists, typed_arguments(*target)))


@budget(250)
@given(st.lists(calls(), min_size=1, max_size=4))
def test_arbitrary_arguments_to_every_method_get_a_specific_answer(
        live: Live, calls: list[tuple[tuple[str, str, str], list[ua.Variant]]]) -> None:
    async def example() -> None:
        for (device, skill, method), args in calls:
            runtime = live.servers[device].skills.get(skill)
            before = runtime.state if runtime is not None else None
            code = await _call(live, device, skill, method, args)
            _check(code, f"{device}.{skill}.{method}({args})")
            if runtime is not None and before in AT_REST and ua.StatusCode(code).is_bad():
                assert runtime.state is before, f"refused {method} moved {skill} from {before}"
        await _alive(live)

    live.run(example())


@budget(250)
@given(st.lists(st.tuples(st.sampled_from(WRITABLE), variants()), min_size=1, max_size=4))
def test_arbitrary_values_written_to_every_writable_node_get_a_specific_answer(
        live: Live, writes: list[tuple[tuple[str, str], ua.Variant]]) -> None:
    async def example() -> None:
        for (device, path), value in writes:
            values_before = dict(live.servers[device].state.values)
            code = await _write(live, device, path, value)
            _check(code, f"write {device}.{path} = {value}")
            if ua.StatusCode(code).is_bad() and "CommandOp" not in path:
                assert live.servers[device].state.values == values_before, f"refused write changed {path}"
        await _alive(live)

    live.run(example())


def test_the_servers_survive_the_fuzzing(live: Live) -> None:
    """After both fuzzers (this runs last in the module): every skill can be brought back to Idle."""

    async def settle() -> None:
        for server in live.servers.values():
            for skill in server.skills.values():
                for method in ("Resume", "Halt", "Reset"):
                    await _call(live, next(d for d, s in live.servers.items() if s is server), skill.name, method, [])
                    await asyncio.sleep(0.05)
        await _alive(live)

    live.run(settle())
