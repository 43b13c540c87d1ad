"""The demo as a person uses it: Ctrl-C halts the tree and says so; secure mode leaves no account
or certificate in the user's own state folder."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from opcua_skills.demo import DemoOptions, run_demo

ROOT = Path(__file__).resolve().parents[2]

pytestmark = pytest.mark.timeout(120)


def test_ctrl_c_halts_the_tree_waits_for_the_halt_and_exits_130(tmp_path: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OPCUA_SKILLS_STATE_DIR": str(tmp_path / "state"),
           "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "demo", "--realtime", "--no-live", "--no-fault",
                             "--output", str(tmp_path / "out")], cwd=tmp_path, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    lines = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        lines.append(line)
        if "operator enters" in line:
            break
    time.sleep(1.0)  # the axis is moving now (real time: 3 s to the target)
    interrupted_at = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    took = time.monotonic() - interrupted_at
    text = "".join(lines) + out
    assert proc.returncode == 130, text + err
    assert "interrupted: halted Axis.MoveAbsolute" in text
    assert "outcome           INTERRUPTED" in text
    assert "Traceback" not in err
    assert took < 10, f"the halt took {took:.1f} s"
    assert "Robot.MoveTo" not in text.split("skills run")[-1].split("\n")[0], "the tree acted after Ctrl-C:\n" + text


@pytest.mark.asyncio
async def test_secure_demo_keeps_its_users_and_certificates_out_of_the_users_state_folder(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OPCUA_SKILLS_STATE_DIR", raising=False)
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "home-state"))
    lines: list[str] = []
    summary = await run_demo(DemoOptions(output=tmp_path, live=False, print=lines.append, secure=True))
    assert summary.ok, lines
    assert not (tmp_path / "home-state").exists() or not any((tmp_path / "home-state").rglob("*"))
    assert "OPCUA_SKILLS_STATE_DIR" not in os.environ
