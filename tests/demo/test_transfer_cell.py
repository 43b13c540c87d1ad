"""The second shipped cell (devices/transfer): two slides, an arm and a vacuum gripper move a box.

In process (accelerated): the cell runner runs the cell's tree file and the box, simulated in the
gripper's pybullet world, ends resting on the outfeed station. Gripping where there is no box
fails with the simulation's reason. On the command line (real time): `cell up` + `run --goal
box.at_place` (planned from the simulated state) and `cell up` + `cell run`.
"""

from __future__ import annotations

import asyncio
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from cli_rig import ROOT, cell_up, cli

from opcua_skills.checks import checked_cell
from opcua_skills.client import Module
from opcua_skills.client.cell import CellRunOptions, run_cell
from opcua_skills.server import DeviceServer

CELL = ROOT / "opcua_skills" / "devices" / "transfer" / "cell.yaml"

pytestmark = pytest.mark.timeout(180)


async def serve_accelerated() -> list[DeviceServer]:
    _cell, specs = checked_cell(CELL)
    servers = []
    for spec in specs:
        spec = spec.model_copy(deep=True)
        spec.sim["speed"] = "max"
        servers.append(DeviceServer(spec, journal=None))
    for server in servers:
        await server.start()
    return servers


@pytest.mark.asyncio
async def test_the_cells_tree_moves_the_simulated_box_to_the_outfeed_station(tmp_path: Path) -> None:
    cell, _ = checked_cell(CELL)
    servers = await serve_accelerated()
    try:
        gripper = next(s for s in servers if s.name == "Gripper")
        assert gripper.state["BoxOnPick"] and not gripper.state["BoxOnPlace"]
        outcome = await run_cell([s.endpoint for s in servers], cell, CELL,
                                 CellRunOptions(live=False, output=tmp_path, say=lambda _l: None, timeout=60))
        assert outcome.ok, outcome.text()
        box = gripper.state
        assert box["BoxOnPlace"] and not box["BoxOnPick"] and not box["Holding"]
        assert abs(box["BoxX"] - 0.5) < 0.01 and abs(box["BoxY"] - 0.3) < 0.01
        assert abs(box["BoxZ"] - 0.275) < 0.002  # resting on the station top, 0.25 + half the box
    finally:
        for server in servers:
            await server.stop()


@pytest.mark.asyncio
async def test_grip_without_a_box_under_the_cup_is_refused_by_the_simulated_precondition() -> None:
    servers = await serve_accelerated()
    try:
        async with Module.connect([s.endpoint for s in servers]) as module:
            grip = module.skill("Gripper.Grip", X=0.2, Y=0.0, Z=0.3)
            result = await module.run(grip, timeout=10)
            assert not result.ok
            assert "CupAtBox" in result.failure_reason
    finally:
        for server in servers:
            await server.stop()


def gripper_state(endpoints_file: Path, cwd: Path) -> dict[str, object]:
    out = cli("browse", "--endpoints-file", str(endpoints_file), "--json", cwd=cwd)
    assert out.returncode == 0, out.stderr
    gripper = next(d for d in json.loads(out.stdout) if d["device"] == "Gripper")
    return {v["name"]: v["value"] for v in gripper["state"]}


def assert_dashboard_shows_the_gripper(endpoints_file: Path, cwd: Path) -> None:
    """``dashboard --endpoints-file`` serves the cell's devices: its state API lists the gripper's box."""
    import urllib.request

    env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "dashboard", "--endpoints-file", str(endpoints_file),
                             "--port", "0"], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert line.startswith("dashboard at "), line + proc.stderr.read() if proc.stderr else line
        url = line.split()[2]
        with urllib.request.urlopen(f"{url.rstrip('/')}/api/state", timeout=10) as reply:
            state = json.loads(reply.read())
        assert "Gripper" in json.dumps(state) and "BoxOnPlace" in json.dumps(state)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)


def test_cell_up_then_run_goal_and_cell_run_on_the_command_line(tmp_path: Path) -> None:
    with cell_up(CELL, "BoxTransfer", tmp_path, wait_s=60) as file:
        planned = cli("run", "--goal", "box.at_place", "--endpoints-file", str(file), "--quiet", cwd=tmp_path)
        assert planned.returncode == 0, planned.stdout + planned.stderr
        assert "Gripper.Grip" in planned.stdout and "Gripper.Release" in planned.stdout
        assert gripper_state(file, tmp_path)["BoxOnPlace"] is True
        unreachable = cli("run", "--goal", "box.at_pick", "--endpoints-file", str(file), cwd=tmp_path)
        assert unreachable.returncode == 1 and "no skill achieves box.at_pick" in unreachable.stderr

        async def reset_box() -> None:
            async with Module.connect([ln for ln in file.read_text().splitlines() if not ln.startswith("#")]) as m:
                await m.devices["Gripper"].call("ResetBox")

        asyncio.run(reset_box())
        assert gripper_state(file, tmp_path)["BoxOnPick"] is True
        ran = cli("cell", "run", str(CELL), "--no-live", cwd=tmp_path, timeout=120)
        assert ran.returncode == 0, ran.stdout + ran.stderr
        state = gripper_state(file, tmp_path)
        assert state["BoxOnPlace"] is True and state["BoxOnPick"] is False
        assert_dashboard_shows_the_gripper(file, tmp_path)
