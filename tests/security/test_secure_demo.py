"""The paper's cell end to end in secure mode: four secure servers, the orchestrator as an Engineer."""

from __future__ import annotations

from pathlib import Path

import pytest

from opcua_skills.demo import DemoOptions, run_demo
from opcua_skills.security.users import UserStore


@pytest.mark.timeout(120)
async def test_demo_task_succeeds_in_secure_mode(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("OPCUA_SKILLS_STATE_DIR", str(tmp_path / "state"))
    lines: list[str] = []
    endpoints: list[str] = []

    def say(line: str) -> None:
        lines.append(line)
        if "serving at" in line:
            endpoints.append(line.rsplit(" ", 1)[-1])

    summary = await run_demo(DemoOptions(output=tmp_path, live=False, print=say, secure=True))
    assert summary.outcome == "SUCCESS", (summary.failure_reason, lines)
    assert summary.faults_recovered == summary.faults_injected == 1
    assert any("logs in as demo-orchestrator (Engineer)" in line for line in lines)
    assert set(UserStore(tmp_path / "state" / "users.json").users()) == {"demo-orchestrator"}
    trusted = sorted(p.name for p in (tmp_path / "state" / "pki" / "trusted").iterdir())
    assert len(trusted) == 5, "four device certificates and the orchestrator's"
    assert len(endpoints) == 4
