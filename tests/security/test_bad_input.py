"""Bad input from a real client (issue 7, item 3): every case names its status code, then the state
is read back unchanged and a second client is still served.

Already pinned elsewhere, not repeated here: Start with too many arguments, a string, a Boolean,
out of range, NaN, +inf or an array (``test_start_rejections_change_nothing``), a false
precondition, commands not allowed in Idle, arguments to Reset, parameter writes out of range,
of a string or NaN, and writes or Start while running (all in ``tests/server/test_server_contract.py``);
an undefined condition and broken YAML given to ``serve`` (``tests/cli/test_cli_serve.py``).

The Station (``devices/station.yaml``) has only Double parameters, so a second test double,
Probe (``probe.yaml`` beside this file), carries the other types: a String, a Float, an Int32, a Boolean and a Double[3] parameter,
and writable String and Double[3] state.

Unknown nodes and methods, and writes to what is not writable, answer OPC UA Part 4's codes
(asyncua alone would answer BadUserAccessDenied, BadNodeIdInvalid or BadNothingToDo): the
host's write path and the call path check them first.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import socket
import subprocess
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, ua

from opcua_skills.codec import MAX_STRING
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer, free_port

ROOT = Path(__file__).resolve().parents[2]
S = ua.StatusCodes
D, F, I32, I64, STR, B = (ua.VariantType.Double, ua.VariantType.Float, ua.VariantType.Int32, ua.VariantType.Int64,
                          ua.VariantType.String, ua.VariantType.Boolean)
MIB = 1 << 20

PROBE = Path(__file__).with_name("probe.yaml")


def V(value: Any, vtype: ua.VariantType, **kw: Any) -> ua.Variant:
    return ua.Variant(value, vtype, **kw)


@dataclass(frozen=True)
class Case:
    """One bad request: ``op`` on ``node`` (a path under the device), answered with ``expected``."""

    id: str
    device: str  # Station | Probe
    op: str  # write | call | read
    node: str
    value: Any = None  # write: a Variant; call: a tuple of Variants
    expected: int = S.Good
    obj: str | None = None  # call: the ObjectId's path (default: the method's parent)


TARGET = "Skills.Move.ParameterSet.Target"
MOVE, COUNT = "Skills.Move", "Skills.Count"
CFG = "Skills.Configure"


def p(name: str) -> str:
    return f"{CFG}.ParameterSet.{name}"


def start(*args: ua.Variant) -> tuple[ua.Variant, ...]:
    return args


GOOD_PROBE_ARGS = (V("a", STR), V(1.0, F), V(1, I32))

CASES = [
    # -- DESIGN section 4 rejections not pinned by the contract tests ----------------------------
    Case("start-minus-inf", "Station", "call", f"{MOVE}.Start", start(V(-math.inf, D)), S.BadOutOfRange),
    Case("start-second-argument-nan", "Station", "call", f"{MOVE}.Start", start(V(50.0, D), V(math.nan, D)),
         S.BadOutOfRange),
    Case("start-second-argument-over-max", "Station", "call", f"{MOVE}.Start", start(V(50.0, D), V(61.0, D)),
         S.BadOutOfRange),
    Case("start-string-second-argument", "Station", "call", f"{MOVE}.Start", start(V(50.0, D), V("1", STR)),
         S.BadTypeMismatch),
    Case("abort-with-argument", "Station", "call", f"{MOVE}.Abort", start(V(1, I32)), S.BadInvalidArgument),
    Case("halt-with-argument", "Station", "call", f"{MOVE}.Halt", start(V(1.0, D)), S.BadInvalidArgument),
    Case("write-the-unset-value", "Station", "write", TARGET, V(-1.0, D), S.BadOutOfRange),
    Case("write-below-min", "Station", "write", TARGET, V(-0.001, D), S.BadOutOfRange),
    Case("write-plus-inf", "Station", "write", TARGET, V(math.inf, D), S.BadOutOfRange),
    Case("write-minus-inf", "Station", "write", TARGET, V(-math.inf, D), S.BadOutOfRange),
    Case("write-null-variant", "Station", "write", TARGET, ua.Variant(), S.BadTypeMismatch),
    Case("commandop-string", "Station", "write", f"{MOVE}.CommandOp", V("4", STR), S.BadTypeMismatch),
    Case("commandop-double", "Station", "write", f"{MOVE}.CommandOp", V(4.0, D), S.BadTypeMismatch),
    Case("commandop-array", "Station", "write", f"{MOVE}.CommandOp", V([4], ua.VariantType.UInt32),
         S.BadTypeMismatch),
    Case("commandop-negative", "Station", "write", f"{MOVE}.CommandOp", V(-4, I32), S.BadOutOfRange),
    Case("commandop-huge", "Station", "write", f"{MOVE}.CommandOp", V(2**40, ua.VariantType.UInt64),
         S.BadOutOfRange),
    Case("commandop-hold-in-idle", "Station", "write", f"{MOVE}.CommandOp", V(16, ua.VariantType.UInt32),
         S.BadInvalidState),
    Case("commandop-unhold-in-idle", "Station", "write", f"{MOVE}.CommandOp", V(32, ua.VariantType.UInt32),
         S.BadInvalidState),
    Case("method-without-arguments", "Station", "call", "Methods.SetError", (), S.BadInvalidArgument),
    Case("method-extra-argument", "Station", "call", "Methods.SetError", (V(True, B), V(True, B)),
         S.BadInvalidArgument),
    Case("method-string-for-boolean", "Station", "call", "Methods.SetError", (V("yes", STR),), S.BadTypeMismatch),
    Case("method-integer-for-boolean", "Station", "call", "Methods.SetError", (V(1, I64),), S.BadTypeMismatch),
    Case("method-array-for-boolean", "Station", "call", "Methods.SetError", (V([True], B),), S.BadTypeMismatch),
    # -- NaN and infinity for Float and Double ------------------------------------------------
    Case("float-nan", "Probe", "write", p("Gain"), V(math.nan, F), S.BadOutOfRange),
    Case("float-plus-inf", "Probe", "write", p("Gain"), V(math.inf, F), S.BadOutOfRange),
    Case("float-minus-inf", "Probe", "write", p("Gain"), V(-math.inf, F), S.BadOutOfRange),
    Case("start-float-nan", "Probe", "call", f"{CFG}.Start", (V("a", STR), V(math.nan, F)), S.BadOutOfRange),
    Case("double-array-nan", "Probe", "write", p("Pose"), V([math.nan, 0.0, 0.0], D), S.BadOutOfRange),
    Case("double-array-inf-state", "Probe", "write", "State.Offsets", V([0.0, math.inf, 0.0], D), S.BadOutOfRange),
    Case("start-double-array-nan", "Probe", "call", f"{CFG}.Start", (*GOOD_PROBE_ARGS, V([0.0, math.nan, 0.0], D)),
         S.BadOutOfRange),
    # -- strings where numbers belong, and the reverse -----------------------------------------
    Case("string-for-int32", "Probe", "write", p("Steps"), V("5", STR), S.BadTypeMismatch),
    Case("string-for-boolean", "Probe", "write", p("Enabled"), V("true", STR), S.BadTypeMismatch),
    Case("string-for-float", "Probe", "write", p("Gain"), V("1.0", STR), S.BadTypeMismatch),
    Case("double-for-string", "Probe", "write", p("Name"), V(1.0, D), S.BadTypeMismatch),
    Case("int32-for-string", "Probe", "write", p("Name"), V(1, I32), S.BadTypeMismatch),
    Case("bytestring-for-string", "Probe", "write", p("Name"), V(b"x", ua.VariantType.ByteString),
         S.BadTypeMismatch),
    Case("double-for-string-state", "Probe", "write", "State.Label", V(1.0, D), S.BadTypeMismatch),
    Case("double-for-int32", "Probe", "write", p("Steps"), V(5.0, D), S.BadTypeMismatch),
    Case("int64-for-int32", "Probe", "write", p("Steps"), V(5, I64), S.BadTypeMismatch),
    Case("boolean-for-int32", "Probe", "write", p("Steps"), V(True, B), S.BadTypeMismatch),
    Case("int32-for-boolean", "Probe", "write", p("Enabled"), V(1, I32), S.BadTypeMismatch),
    Case("double-for-float", "Probe", "write", p("Gain"), V(1.0, D), S.BadTypeMismatch),
    Case("int32-over-max", "Probe", "write", p("Steps"), V(101, I32), S.BadOutOfRange),
    Case("start-number-for-string", "Probe", "call", f"{CFG}.Start", (V(1.0, D),), S.BadTypeMismatch),
    Case("start-localizedtext-for-string", "Probe", "call", f"{CFG}.Start",
         (V(ua.LocalizedText("a"), ua.VariantType.LocalizedText),), S.BadTypeMismatch),
    Case("method-number-for-string", "Probe", "call", "Methods.Note", (V(1.0, D),), S.BadTypeMismatch),
    # -- oversized strings and arrays (MAX_STRING characters; arrays of exactly their length) -----
    Case("string-1mib-parameter", "Probe", "write", p("Name"), V("x" * MIB, STR), S.BadOutOfRange),
    Case("string-one-over-max", "Probe", "write", p("Name"), V("x" * (MAX_STRING + 1), STR), S.BadOutOfRange),
    Case("string-1mib-state", "Probe", "write", "State.Label", V("x" * MIB, STR), S.BadOutOfRange),
    Case("string-1mib-start", "Probe", "call", f"{CFG}.Start", (V("x" * MIB, STR),), S.BadOutOfRange),
    Case("string-1mib-method", "Probe", "call", "Methods.Note", (V("x" * MIB, STR),), S.BadOutOfRange),
    Case("string-1mib-for-double", "Station", "write", TARGET, V("x" * MIB, STR), S.BadTypeMismatch),
    Case("array-100k-parameter", "Probe", "write", p("Pose"), V([0.0] * 100_000, D), S.BadInvalidArgument),
    Case("array-100k-state", "Probe", "write", "State.Offsets", V([0.0] * 100_000, D), S.BadInvalidArgument),
    Case("array-100k-start", "Probe", "call", f"{CFG}.Start", (*GOOD_PROBE_ARGS, V([0.0] * 100_000, D)),
         S.BadInvalidArgument),
    Case("array-100k-for-scalar", "Station", "write", TARGET, V([0.0] * 100_000, D), S.BadTypeMismatch),
    # -- wrong array dimensions ---------------------------------------------------------------
    Case("scalar-for-array", "Probe", "write", p("Pose"), V(0.5, D), S.BadTypeMismatch),
    Case("array-too-short", "Probe", "write", p("Pose"), V([0.1, 0.2], D), S.BadInvalidArgument),
    Case("array-too-long", "Probe", "write", p("Pose"), V([0.1, 0.2, 0.3, 0.4], D), S.BadInvalidArgument),
    Case("array-empty", "Probe", "write", p("Pose"), V([], D, is_array=True), S.BadInvalidArgument),
    Case("matrix-2x3-for-array", "Probe", "write", p("Pose"), V([[0.1] * 3, [0.2] * 3], D, Dimensions=[2, 3]),
         S.BadTypeMismatch),
    Case("matrix-3x1-for-array", "Probe", "write", p("Pose"), V([[0.1], [0.2], [0.3]], D, Dimensions=[3, 1]),
         S.BadTypeMismatch),
    Case("matrix-2x3-for-array-state", "Probe", "write", "State.Offsets",
         V([[0.1] * 3, [0.2] * 3], D, Dimensions=[2, 3]), S.BadTypeMismatch),
    Case("float-array-for-double-array", "Probe", "write", p("Pose"), V([0.1, 0.2, 0.3], F), S.BadTypeMismatch),
    Case("array-element-out-of-range", "Probe", "write", p("Pose"), V([2.0, 0.0, 0.0], D), S.BadOutOfRange),
    Case("array-for-string", "Probe", "write", p("Name"), V(["a", "b"], STR), S.BadTypeMismatch),
    Case("start-scalar-for-array", "Probe", "call", f"{CFG}.Start", (*GOOD_PROBE_ARGS, V(0.5, D)),
         S.BadTypeMismatch),
    Case("start-matrix-for-array", "Probe", "call", f"{CFG}.Start",
         (*GOOD_PROBE_ARGS, V([[0.1] * 3, [0.2] * 3], D, Dimensions=[2, 3])), S.BadTypeMismatch),
    # -- unknown NodeIds and methods called on the wrong object ---------------------------------
    Case("read-unknown-node", "Station", "read", "Nope", expected=S.BadNodeIdUnknown),
    Case("read-unknown-namespace", "Station", "read", "ns=77", expected=S.BadNodeIdUnknown),
    Case("write-unknown-node", "Station", "write", "Nope", V(1.0, D), S.BadNodeIdUnknown),
    Case("call-unknown-method", "Station", "call", f"{MOVE}.Nope", (), S.BadMethodInvalid, obj=MOVE),
    Case("call-on-unknown-object", "Station", "call", f"{MOVE}.Start", (V(5.0, D),), S.BadNodeIdUnknown,
         obj="Nope"),
    Case("call-a-variable", "Station", "call", f"{MOVE}.StateCur", (), S.BadMethodInvalid, obj=MOVE),
    Case("start-of-move-on-count", "Station", "call", f"{MOVE}.Start", (V(5.0, D),), S.BadMethodInvalid, obj=COUNT),
    Case("start-of-move-on-server-object", "Station", "call", f"{MOVE}.Start", (V(5.0, D),), S.BadMethodInvalid,
         obj="i=2253"),
    Case("device-method-on-a-skill", "Station", "call", "Methods.SetError", (V(True, B),), S.BadMethodInvalid,
         obj=MOVE),  # its Methods folder and the device object itself are accepted
    # -- writes to what is not writable ---------------------------------------------------------
    Case("write-state-variable", "Station", "write", "State.Position", V(1.0, D), S.BadNotWritable),
    Case("write-statecur", "Station", "write", f"{MOVE}.StateCur", V(64, ua.VariantType.UInt32),
         S.BadNotWritable),
    Case("write-condition", "Station", "write", "Conditions.NoError", V(False, B), S.BadNotWritable),
    Case("write-result", "Station", "write", f"{MOVE}.Result", V("Success", STR), S.BadNotWritable),
]


@dataclass
class Rig:
    """The two devices, a client on each, and a second ("witness") client on each."""

    servers: dict[str, DeviceServer]
    clients: dict[str, Client]
    witnesses: dict[str, Client]
    ns: dict[str, int]

    def nodeid(self, device: str, path: str) -> ua.NodeId:
        if path.startswith("i="):
            return ua.NodeId.from_string(path)
        return ua.NodeId(f"{device}.{path}" if path else device, self.ns[device])


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def rig(station: DeviceServer, client: Client) -> AsyncIterator[Rig]:
    async with DeviceServer(load_device(PROBE)) as probe:
        async with Client(probe.endpoint) as probe_client, Client(probe.endpoint) as probe_witness, \
                Client(station.endpoint) as station_witness:
            ns = {"Station": await client.get_namespace_index("urn:opcua-skills:Station"),
                  "Probe": await probe_client.get_namespace_index("urn:opcua-skills:Probe")}
            yield Rig({"Station": station, "Probe": probe}, {"Station": client, "Probe": probe_client},
                      {"Station": station_witness, "Probe": probe_witness}, ns)


async def snapshot(rig: Rig, device: str) -> dict[str, Any]:
    """The device's state as the server holds it and as a client reads it."""
    server = rig.servers[device]
    nodes = []
    for sname, skill in server.skills.items():
        n = skill.nodes
        nodes += [n.state_cur, n.current_state, n.exec_state, n.command_en, n.result, n.failure_reason,
                  *n.parameters.values(), *n.results.values()]
        del sname
    nodes += [rig.nodeid(device, f"State.{v}") for v in server.spec.state]
    nodes += [rig.nodeid(device, f"Conditions.{c}") for c in server.spec.conditions]
    values = await rig.clients[device].read_values([rig.clients[device].get_node(n) for n in nodes])
    return {
        "wire": [v.Text if isinstance(v, ua.LocalizedText) else v for v in values],
        "values": dict(server.state.values),
        "skills": {s: (k.state, k.result, k.failure_reason) for s, k in server.skills.items()},
        "driver_calls": len(getattr(server.driver, "calls", [])),
    }


async def still_serving(rig: Rig, device: str) -> None:
    """A second client reads a skill's state and makes a harmless call (Good)."""
    witness = rig.witnesses[device]
    skill = next(iter(rig.servers[device].skills.values()))
    assert await witness.get_node(skill.nodes.state_cur).read_value() == 16  # Idle
    if device == "Station":
        methods = witness.get_node(rig.nodeid(device, "Methods"))
        assert await methods.call_method(rig.nodeid(device, "Methods.SetError"), False) is None


async def perform(rig: Rig, case: Case) -> int:
    """Send the case's request from the device's client; return the status code it got."""
    client = rig.clients[case.device]
    node = client.get_node(ua.NodeId("X", 77) if case.node == "ns=77" else rig.nodeid(case.device, case.node))
    try:
        if case.op == "read":
            await node.read_value()
        elif case.op == "write":
            await node.write_value(case.value)
        else:
            obj_path = case.node.rsplit(".", 1)[0] if case.obj is None else case.obj
            obj = client.get_node(rig.nodeid(case.device, obj_path))
            await obj.call_method(node.nodeid, *case.value)
    except ua.UaStatusCodeError as err:
        return int(err.code)
    return S.Good


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
async def test_bad_input_is_refused_with_its_code_and_changes_nothing(rig: Rig, case: Case) -> None:
    before = await snapshot(rig, case.device)
    code = await perform(rig, case)
    assert code == case.expected, f"{case.id}: {ua.StatusCode(code).name} != {ua.StatusCode(case.expected).name}"
    await asyncio.sleep(0.02)  # a refusal that started something would show by now
    assert await snapshot(rig, case.device) == before
    await still_serving(rig, case.device)


def test_every_case_names_a_bad_status_code() -> None:
    assert all(ua.StatusCode(c.expected).is_bad() for c in CASES)
    assert len({c.id for c in CASES}) == len(CASES)


async def test_longest_allowed_string_is_accepted(rig: Rig) -> None:
    """The bound is MAX_STRING characters: exactly that many is fine (and restored after)."""
    node = rig.clients["Probe"].get_node(rig.nodeid("Probe", p("Name")))
    before = await node.read_value()
    await node.write_value(V("y" * MAX_STRING, STR))
    assert await node.read_value() == "y" * MAX_STRING
    await node.write_value(V(before, STR))


async def test_message_over_the_transport_limit_closes_only_that_connection(rig: Rig) -> None:
    """5 MiB in one write exceeds max_message_size (4 MiB): BadRequestTooLarge, that connection is
    closed, the value is unchanged and other clients carry on."""
    server = rig.servers["Probe"]
    before = await snapshot(rig, "Probe")
    greedy = Client(server.endpoint)
    await greedy.connect()
    try:
        with pytest.raises(ua.UaStatusCodeError) as info:
            await greedy.get_node(rig.nodeid("Probe", p("Name"))).write_value(V("x" * (5 * MIB), STR))
        assert info.value.code == S.BadRequestTooLarge
        with pytest.raises((ConnectionError, ua.UaError)):
            await greedy.get_node(rig.nodeid("Probe", p("Name"))).read_value()
    finally:
        with contextlib.suppress(Exception):  # the server closed it; how asyncua reports that varies
            await greedy.disconnect()
    assert await snapshot(rig, "Probe") == before
    await still_serving(rig, "Probe")


async def test_requests_on_a_closed_session_are_refused_and_change_nothing(rig: Rig) -> None:
    """After CloseSession, a read answers BadSessionIdInvalid (Part 4: the token names no session of
    this channel), a Start sent on it does nothing, and the server goes on serving others."""
    station = rig.servers["Station"]
    before = await snapshot(rig, "Station")
    closed = Client(station.endpoint)
    await closed.connect()
    try:
        await closed.uaclient.close_session(True)
        move = station.skills["Move"].nodes
        with pytest.raises(ua.UaStatusCodeError) as info:
            await closed.get_node(move.state_cur).read_value()
        assert info.value.code == S.BadSessionIdInvalid
        with pytest.raises((ConnectionError, ua.UaError)):
            await closed.get_node(move.root).call_method(move.methods["Start"], 42.0)
    finally:
        with contextlib.suppress(Exception):  # already disconnected by the server
            await closed.disconnect()
    assert await snapshot(rig, "Station") == before
    await still_serving(rig, "Station")
    async with Client(station.endpoint) as fresh:  # and a new session works
        assert await fresh.get_node(station.skills["Move"].nodes.state_cur).read_value() == 16


# -- malformed device files through the command line --------------------------------------------

STATION_TEXT = (ROOT / "devices" / "station.yaml").read_text(encoding="utf-8")


def _line_of(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def _bad_files() -> list[tuple[str, str, str, str]]:
    """(id, file text, needle of the expected line or "" for line 1, reason fragment)."""
    t = STATION_TEXT
    return [
        ("unknown-key", t.replace("min: 0.0, max: 100.0", "mn: 0.0, max: 100.0"), "mn: 0.0", "unknown key 'mn'"),
        ("condition-syntax-error", t.replace('"Target >= 0"', '"Target >= "'), "TargetSet:", "syntax error"),
        ("condition-forbidden-call", t.replace('"not Error"', "\"__import__('os').system('x')\""), "NoError:",
         "condition NoError"),
        ("condition-unknown-name", t.replace('"not Error"', '"not Eror"'), "NoError:", "unknown name 'Eror'"),
        ("condition-power", t.replace('"Target >= 0"', '"Target ** 2 >= 0"'), "TargetSet:", "not allowed"),
        ("condition-not-a-string", t.replace('"not Error"', "[1, 2]"), "NoError:", "expr"),
        ("wrong-type-name", t.replace("Counter:  {type: Int32", "Counter:  {type: Int33"), "Counter:", "Int32"),
        ("default-out-of-range", t.replace("max: 60.0, default: 0.0}", "max: 60.0, default: 99.0}", 1), "Duration:",
         "outside"),
        ("duplicate-key", t.replace("  Error:    {type: Boolean", "  Error:    {type: Double}\n  Error:    {type: Boolean"),
         "Error:    {type: Boolean", "duplicate name 'Error'"),
        ("not-a-mapping", "- just\n- a list\n", "", "must be a mapping"),
        ("python-tag", "device: !!python/object/apply:os.system ['true']\n", "", "device: Input should be a valid string"),
    ]


BAD_FILES = _bad_files()


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "opcua_skills.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=30)


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


@pytest.mark.timeout(60)
@pytest.mark.parametrize(("name", "text", "needle", "reason"), BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_malformed_device_file_names_file_line_reason_and_starts_nothing(
        tmp_path: Path, name: str, text: str, needle: str, reason: str) -> None:
    assert text != STATION_TEXT
    bad = tmp_path / f"{name}.yaml"
    bad.write_text(text, encoding="utf-8")
    line = _line_of(text, needle) if needle else 1
    check = _cli("check", str(bad))
    assert check.returncode == 2, check
    assert f"{bad}:{line}: " in check.stderr and reason in check.stderr, check.stderr
    assert "Traceback" not in check.stderr
    port = free_port()
    serve = _cli("serve", str(ROOT / "devices" / "station.yaml"), str(bad), "--port", str(port))
    assert serve.returncode == 2, serve
    assert f"{bad}:{line}: " in serve.stderr and reason in serve.stderr, serve.stderr
    assert "serving" not in serve.stdout and "opc.tcp://" not in serve.stdout  # not even the good file's server
    assert not _listening(port)


def test_missing_device_file_is_an_error_without_traceback(tmp_path: Path) -> None:
    missing = tmp_path / "nope.yaml"
    proc = _cli("check", str(missing))
    assert proc.returncode == 2
    assert f"{missing}: cannot read" in proc.stderr and "Traceback" not in proc.stderr


# -- bugs this matrix found (fixed in server/device.py), each pinned by name -----------------------

CASE = {c.id: c for c in CASES}


async def test_bug_a_method_called_on_another_object_ran_anyway(rig: Rig) -> None:
    """asyncua calls a linked method for any ObjectId: Move.Start sent to the Count skill (or the
    Server object) started Move. The handlers now answer BadMethodInvalid for a foreign object."""
    for cid in ("start-of-move-on-count", "start-of-move-on-server-object", "device-method-on-a-skill"):
        await test_bad_input_is_refused_with_its_code_and_changes_nothing(rig, CASE[cid])


async def test_bug_commandop_array_answered_bad_internal_error(rig: Rig) -> None:
    """Writing [4] to CommandOp reached int(list) in the guard: BadInternalError; now BadTypeMismatch."""
    await test_bad_input_is_refused_with_its_code_and_changes_nothing(rig, CASE["commandop-array"])
