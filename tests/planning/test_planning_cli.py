"""`opcua-skills plan` and `opcua-skills run --goal` against a real device server."""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path

import pytest

from opcua_skills.server import DeviceServer

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(90)]


async def cli(*args: str) -> tuple[int, str, str]:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills.cli", *args,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    out, err = await asyncio.wait_for(proc.communicate(), 60)
    assert proc.returncode is not None
    return proc.returncode, out.decode(), err.decode()


async def test_plan_prints_the_tree_and_writes_dot_and_xml(station: DeviceServer, tmp_path: Path) -> None:
    station.state.update({"Position": 0.0, "Error": False})
    rc, out, err = await cli("plan", "--goal", "station.no_error", "--goal", "station.at_target",
                             "--endpoint", station.endpoint, "--output", str(tmp_path))
    assert rc == 0, err
    assert "Station.Move" in out and "station.target_set" in out
    assert (tmp_path / "plan.dot").read_text().startswith("digraph")
    assert "Station.Move" in (tmp_path / "plan.xml").read_text()


async def test_run_goal_plans_and_reaches_the_goal(station: DeviceServer) -> None:
    station.state.update({"Position": 0.0, "Error": False, "Move.Target": 25.0})  # a target set on the device
    rc, out, err = await cli("run", "--goal", "station.at_target", "--endpoint", station.endpoint, "--quiet",
                             "--timeout", "30")
    assert rc == 0, out + err
    assert "SUCCESS" in out
    assert station.state["Position"] == 25.0


async def test_run_needs_a_tree_or_goals_and_checks_dataflow(station: DeviceServer) -> None:
    rc, _out, err = await cli("run", "--endpoint", station.endpoint)
    assert rc == 2 and "tree file or --goal" in err
    rc, _out, err = await cli("plan", "--goal", "station.at_target", "--endpoint", station.endpoint,
                              "--dataflow", "Station.Move=Target")
    assert rc == 2 and "Device.Skill.Result=Device.Skill.Parameter" in err
