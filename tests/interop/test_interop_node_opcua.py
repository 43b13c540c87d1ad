"""Interop with node-opcua: a third-party stack browses, starts, halts and resets a skill (DESIGN 12).

The device server runs in this process; ``interop.mjs`` (node-opcua-client, installed by ``npm ci``
in this folder) talks to it over TCP and prints one JSON object of what it saw. The script runs
once per module; each test checks one part of the contract on its observations.
"""

from __future__ import annotations

import asyncio
import json
import os
import shutil
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio

from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State

pytestmark = pytest.mark.asyncio(loop_scope="module")

HERE = Path(__file__).resolve().parent
SCRIPT = HERE / "interop.mjs"
NODE_TIMEOUT = 45.0
TARGET = 42.5


def _require_node_opcua() -> str:
    """The node executable; fails (never skips) when node or node_modules are missing."""
    node = shutil.which("node")
    if node is None:
        pytest.fail("node is not on PATH: install Node.js >= 20, then run `npm ci` in tests/interop")
    if not (HERE / "node_modules" / "node-opcua-client").is_dir():
        pytest.fail("node-opcua-client is not installed: run `npm ci` in tests/interop")
    return node


def node_env() -> dict[str, str]:
    """The environment of a node-opcua script: its default PKI folder (made on first use) in this
    test process's own config folder, so that scripts of parallel test workers never make it at once."""
    config = Path(os.environ["OPCUA_SKILLS_STATE_DIR"]) / "node-config"
    config.mkdir(parents=True, exist_ok=True)
    return {**os.environ, "XDG_CONFIG_HOME": str(config)}


async def run_script(script: Path, *args: str) -> dict[str, Any]:
    """Run a node-opcua script of this folder and return the JSON object of its last line."""
    node = _require_node_opcua()
    proc = await asyncio.create_subprocess_exec(node, str(script), *args, cwd=HERE, env=node_env(),
                                                stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    try:
        stdout, stderr = await asyncio.wait_for(proc.communicate(), NODE_TIMEOUT)
    except TimeoutError:
        proc.kill()
        await proc.wait()
        pytest.fail(f"{script.name} did not finish within {NODE_TIMEOUT} s")
    lines = [ln for ln in stdout.decode().splitlines() if ln.startswith("{")]
    assert lines, f"no JSON from {script.name} (exit {proc.returncode}):\n{stdout.decode()}\n{stderr.decode()}"
    result: dict[str, Any] = json.loads(lines[-1])
    assert result.get("ok") is True, f"{script.name} failed: {result.get('error')}\n{stderr.decode()}"
    assert proc.returncode == 0
    return result


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def observed(station: DeviceServer) -> dict[str, Any]:
    """Run the node-opcua script against the module's Station server and parse its JSON."""
    return await run_script(SCRIPT, station.endpoint, "--device", "Station", "--skill", "Move",
                            "--target", str(TARGET))


async def test_node_opcua_is_installed() -> None:
    """A missing ``node_modules`` is a failure of the suite, not a reason to skip interop."""
    _require_node_opcua()


async def test_namespaces_resolved_from_namespace_array(observed: dict[str, Any]) -> None:
    ns = observed["namespaces"]
    assert ns["array"][ns["types"]] == "urn:opcua-skills:types"
    assert ns["array"][ns["instance"]] == "urn:opcua-skills:Station"


async def test_browse_by_names_reaches_the_stable_node_ids(observed: dict[str, Any]) -> None:
    nodes, i = observed["nodes"], observed["namespaces"]["instance"]
    assert nodes["device"] == f"ns={i};s=Station"
    assert nodes["skill"] == f"ns={i};s=Station.Skills.Move"
    assert nodes["target"] == f"ns={i};s=Station.Skills.Move.ParameterSet.Target"
    assert nodes["stateCur"] == f"ns={i};s=Station.Skills.Move.StateCur"
    assert nodes["start"] == f"ns={i};s=Station.Skills.Move.Start"


async def test_part10_cycle_completes_by_subscription(observed: dict[str, Any]) -> None:
    assert observed["initial_state_cur"] == int(State.IDLE)
    assert observed["write_target"] == "Good"
    assert observed["start"] == "Good"
    assert observed["completed_state_cur"] == int(State.COMPLETED) == 131072
    assert observed["exec_state_completed"] is True
    assert observed["result_after_start"] == "Success"


async def test_transition_events_on_the_server_object(observed: dict[str, Any]) -> None:
    ev = observed["completed_event"]
    assert ev["FromState"] == "Completing"
    assert ev["ToState"] == "Completed"
    assert ev["Transition"] == "CompletingToCompleted"
    assert ev["IntermediateResult"] == "Success"
    assert ev["EventType"].endswith("s=SkillTransitionEventType")
    assert observed["start_events"] == ["Idle->Starting", "Starting->Execute", "Execute->Completing",
                                        "Completing->Completed"]
    reset = observed["reset_event"]
    assert (reset["FromState"], reset["ToState"]) == ("Resetting", "Idle")


async def test_reset_returns_to_idle(observed: dict[str, Any]) -> None:
    assert observed["reset"] == "Good"
    assert observed["idle_after_reset"] is True


async def test_halt_stops_a_running_skill(observed: dict[str, Any]) -> None:
    halt = observed["halt"]
    assert halt == {"start": "Good", "halt": "Good", "stopped": True, "result": "Halted", "reset": "Good",
                    "idle": True}


async def test_bad_calls_are_refused_and_change_nothing(observed: dict[str, Any], station: DeviceServer) -> None:
    assert observed["bad_calls"] == {
        "reset_while_idle": "BadInvalidState",
        "start_string_argument": ["BadInvalidArgument", "BadTypeMismatch"],
        "start_out_of_range": ["BadInvalidArgument", "BadOutOfRange"],
        "start_too_many": "BadTooManyArguments",
    }
    assert observed["state_cur_after_bad_calls"] == int(State.IDLE)
    assert station.skills["Move"].state is State.IDLE


async def test_server_saw_the_written_target(observed: dict[str, Any], station: DeviceServer) -> None:
    # the halt run latched Target / 2; the out-of-range Start must not have latched 1000
    assert station.state.values["Move.Target"] == pytest.approx(TARGET / 2)
    assert station.state.values["Position"] != 1000.0
