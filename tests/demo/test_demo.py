"""The paper's cell end to end, accelerated: the main job of opcua-skills."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from opcua_skills.demo import DemoOptions, run_demo
from opcua_skills.model import load_device

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120)]

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


@pytest.mark.parametrize("planner", [True, False], ids=["backchained", "hand-written"])
async def test_demo_runs_the_task_and_recovers_from_the_fault(tmp_path: Path, planner: bool) -> None:
    lines: list[str] = []
    summary = await run_demo(DemoOptions(output=tmp_path, live=False, print=lines.append,
                                         trace=tmp_path / "trace.jsonl", planner=planner))
    assert summary.ok, summary.text()
    assert summary.wall_s < 60
    assert abs(float(summary.final["axis position"].split()[0]) - 0.6) <= 0.001
    limit = load_device(DEVICES / "axis.yaml").sim["max_velocity_m_s"]
    assert 0 < summary.max_axis_velocity <= limit + 1e-6
    assert summary.faults_injected == 1 and summary.faults_recovered == 1
    assert summary.skills_run["Axis.Reset"] >= 1 and summary.skills_run["Axis.PowerOn"] >= 2
    assert summary.skills_run["HMI.GetAxisPosition"] == 1
    assert summary.skills_run["Robot.MoveTo"] == 1
    tcp = [float(v) for v in summary.final["robot tcp"].strip("[] m").split(",")]
    assert sum((a - b) ** 2 for a, b in zip(tcp, [0.45, 0.1, 0.55], strict=True)) ** 0.5 <= 0.001
    assert (tmp_path / "demo-tree.dot").read_text().startswith("digraph")
    assert "<root" in (tmp_path / "demo-tree.xml").read_text()
    assert (tmp_path / "trace.jsonl").stat().st_size > 0
    assert any("injecting a drive fault" in line for line in lines)


async def test_emergency_stop_nobody_releases_stops_the_axis_and_the_task_waits(tmp_path: Path) -> None:
    """Only a person releases an emergency stop: the task waits for that (the dashboard's
    browser test releases it and the task finishes) until its timeout, here a short one."""
    lines: list[str] = []
    summary = await run_demo(DemoOptions(output=tmp_path, live=False, print=lines.append, fault=False,
                                         emergency_stop_at=0.2, timeout=4.0))
    assert summary.outcome == "FAILURE"
    assert "timed out" in summary.failure_reason  # waited, did not fail on its own
    stopped_at = float(summary.final["axis position"].split()[0])
    assert 0.2 <= stopped_at < 0.6  # stopped on the way, not at the target
    assert "Axis.MoveAbsolute" not in summary.skills_run
    assert summary.estop_reaction_ms is not None  # measured, not judged: see the summary and bench/remote.py
    await asyncio.sleep(0)
