"""Riding through restarts (issue 19, item 4), with real processes and SIGKILL.

The device is ``opcua-skills serve`` (``Served``), the orchestrator ``opcua-skills run TREE``
(``--grace`` and adoption as `cell run` has them) as a subprocess, its task the reactive
``ReactiveFallback(Station.AtTarget, Station.Move)``:

- the device killed mid-move and restarted on the same port: the orchestrator waits for it
  ("waiting for Station to come back") and, as the restarted device is Idle (a device never
  resumes a motion), starts the move again from the current state and exits 0; no traceback;
- the device killed and not restarted: one line naming the device and the cause, exit 1;
- the orchestrator killed mid-move and started again: it adopts the move left running (one
  Start in the journal) and completes; started with a goal that move does not serve, it halts
  and resets it.
"""

from __future__ import annotations

import asyncio
import os
import sys
import time
from pathlib import Path

import pytest
from fault_rig import DEVICES, Served, transitions

from opcua_skills.client import Module
from opcua_skills.statemachine import State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120)]


MOVE = """<root BTCPP_format="4"><BehaviorTree ID="MainTree">
  <ReactiveFallback><Station.AtTarget/><Station.Move Target="{target}" Duration="{duration}"/></ReactiveFallback>
</BehaviorTree></root>"""
NO_ERROR = """<root BTCPP_format="4"><BehaviorTree ID="MainTree"><Station.NoError/></BehaviorTree></root>"""


class Orchestrator:
    """``opcua-skills run TREE --endpoint EP --quiet`` as a subprocess."""

    def __init__(self, folder: Path, endpoint: str, xml: str, *extra: str, **values: float) -> None:
        tree = folder / f"tree{len(list(folder.glob('tree*.xml')))}.xml"
        tree.write_text(xml.format(**values), encoding="utf-8")
        self.cmd = [sys.executable, "-m", "opcua_skills.cli", "run", str(tree), "--endpoint", endpoint,
                    "--quiet", *extra]
        self.proc: asyncio.subprocess.Process | None = None

    async def start(self) -> None:
        self.proc = await asyncio.create_subprocess_exec(*self.cmd, stdout=asyncio.subprocess.PIPE,
                                                         stderr=asyncio.subprocess.PIPE, env=dict(os.environ))

    async def finish(self, timeout: float = 60.0) -> tuple[int, str, str]:
        assert self.proc is not None
        out, err = await asyncio.wait_for(self.proc.communicate(), timeout)
        assert self.proc.returncode is not None
        return self.proc.returncode, out.decode(), err.decode()

    async def kill(self) -> None:
        assert self.proc is not None
        self.proc.kill()
        await self.proc.wait()


async def wait_for_state(endpoint: str, state: State, timeout: float = 20.0) -> None:
    async with Module.connect([endpoint]) as module:
        async with asyncio.timeout(timeout):
            while module.skills["Station.Move"].state is not state:
                await asyncio.sleep(0.02)


async def moving(folder: Path, served: Served, *extra: str, **values: float) -> Orchestrator:
    """An orchestrator running MOVE, once the move is in Execute."""
    orchestrator = Orchestrator(folder, served.endpoint, MOVE, *extra, **values)
    await orchestrator.start()
    await wait_for_state(served.endpoint, State.EXECUTE)
    return orchestrator


def last_results(served: Served) -> dict[str, float]:
    return [e for e in served.journal() if e.get("to") == "Completed"][-1]["results"]


def starts(served: Served) -> int:
    return sum(1 for t in transitions(served.journal(), "Move") if t[2] == "Starting")


async def test_device_killed_mid_move_and_restarted_at_once_the_task_continues(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        orchestrator = await moving(tmp_path, served, "--grace", "10", target=42.0, duration=3.0)
        served.kill()
        await served.wait_dead()
        await served.start()  # at once: back after its start-up time (1.1-1.4 s on an idle machine)
        code, out, err = await orchestrator.finish()
    finally:
        await served.stop()
    assert code == 0, (out, err)
    assert "waiting for Station to come back" in err
    assert "Traceback" not in err and "Traceback" not in out
    restarted = [e for e in served.journal() if e.get("event") == "restarted"]
    assert [(e["skill"], e["state"]) for e in restarted] == [("Move", "Execute")]
    assert starts(served) == 2, transitions(served.journal(), "Move")
    assert last_results(served) == {"Reached": 42.0}


async def test_device_that_does_not_come_back_fails_the_task_in_one_line_after_the_grace(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        orchestrator = await moving(tmp_path, served, "--grace", "1.5", target=42.0, duration=5.0)
        served.kill()
        t_kill = time.monotonic()
        code, out, err = await orchestrator.finish()
        took = time.monotonic() - t_kill
    finally:
        await served.stop()
    assert code == 1, (out, err)
    assert 1.5 <= took < 10, took
    assert "Traceback" not in err and "Traceback" not in out
    failure = [ln for ln in out.splitlines() if "did not come back" in ln]
    assert failure and "Station did not come back within 1.5 s" in failure[0], out


async def test_orchestrator_killed_mid_move_and_started_again_adopts_the_move(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        first = await moving(tmp_path, served, target=17.0, duration=3.0)
        await first.kill()
        second = Orchestrator(tmp_path, served.endpoint, MOVE, target=17.0, duration=3.0)
        await second.start()
        code, out, err = await second.finish()
    finally:
        await served.stop()
    assert code == 0, (out, err)
    assert "refused" not in out
    assert starts(served) == 1, transitions(served.journal(), "Move")
    assert last_results(served) == {"Reached": 17.0}


async def test_restarted_orchestrator_halts_and_resets_a_skill_its_goals_do_not_need(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        first = await moving(tmp_path, served, target=17.0, duration=30.0)
        await first.kill()
        second = Orchestrator(tmp_path, served.endpoint, NO_ERROR)
        await second.start()
        code, out, err = await second.finish()
        moves = transitions(served.journal(), "Move")
    finally:
        await served.stop()
    assert code == 0, (out, err)
    assert "left running by an earlier run" in err
    assert ("Move", "Execute", "Stopping") in moves and moves[-1][2] == "Idle", moves
