"""Round trips on the command line with a cell a user writes (tests/fixtures/feeder_cell).

``cell up`` serves the cell on free ports and writes its endpoints file; one option
(``--endpoints-file``) is all ``cell run``, ``plan``, ``run`` and ``browse`` need after it; what
``plan``, ``run --goal`` and ``cell run`` write, ``run`` runs again (SUCCESS on live servers).
``cell run --web`` serves the dashboard, restarts the task on ``POST /api/task`` and ends on Ctrl-C.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import pytest
from cli_rig import ROOT, cli
from cli_rig import cell_up as running_cell

pytestmark = pytest.mark.timeout(180)

CELL = ROOT / "tests" / "fixtures" / "feeder_cell" / "cell.yaml"


@pytest.fixture(scope="module")
def cell_up(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    """``cell up`` on free ports; yields the endpoints file it wrote."""
    with running_cell(CELL, "FeederCell", tmp_path_factory.mktemp("cell"), wait_s=60) as file:
        yield file
    assert not file.exists(), "cell up leaves no endpoints file behind"


def test_cell_up_writes_the_endpoints_one_option_reads(cell_up: Path) -> None:
    lines = [ln for ln in cell_up.read_text().splitlines() if not ln.startswith("#")]
    assert len(lines) == 2 and all(ln.startswith("opc.tcp://127.0.0.1:") for ln in lines)
    browsed = cli("browse", "--endpoints-file", str(cell_up), cwd=cell_up.parent)
    assert browsed.returncode == 0, browsed.stderr
    assert "device Feeder" in browsed.stdout and "device Desk" in browsed.stdout


def test_a_second_cell_up_does_not_take_over_the_endpoints_file(cell_up: Path) -> None:
    second = cli("cell", "up", str(CELL), "--free-ports", cwd=cell_up.parent)
    assert second.returncode == 2
    assert "belongs to a running `cell up`" in second.stderr and "Traceback" not in second.stderr


def test_cell_run_reads_the_endpoints_file_and_its_tree_runs_again(cell_up: Path) -> None:
    work = cell_up.parent
    ran = cli("cell", "run", str(CELL), "--operator-value", "4", "--no-live", cwd=work)  # <Cell>.endpoints here
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "SUCCESS" in ran.stdout and "Desk operator enters 4" in ran.stdout
    tree = work / "cell-output" / "cell-tree.xml"
    again = cli("run", str(tree), "--endpoints-file", str(cell_up), "--operator-value", "6", "--quiet", cwd=work)
    assert again.returncode == 0, again.stdout + again.stderr
    assert "SUCCESS" in again.stdout


def test_plan_writes_xml_that_run_executes(cell_up: Path) -> None:
    work = cell_up.parent
    planned = cli("plan", "--goal", "Feeder.Pushed", "--endpoints-file", str(cell_up),
                  "--dataflow", "Desk.AskCount.Position=Feeder.Push.Strokes", cwd=work)
    assert planned.returncode == 0, planned.stderr
    ran = cli("run", "plan-output/plan.xml", "--endpoints-file", str(cell_up), "--operator-value", "2", "--quiet",
              cwd=work)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    assert "SUCCESS" in ran.stdout


def test_run_goal_writes_a_tree_that_runs_again(cell_up: Path) -> None:
    work = cell_up.parent
    ran = cli("run", "--goal", "feeder.powered", "--endpoints-file", str(cell_up), "--quiet", "--output", "out",
              cwd=work)
    assert ran.returncode == 0, ran.stdout + ran.stderr
    again = cli("run", "out/run-tree.xml", "--endpoints-file", str(cell_up), "--quiet", cwd=work)
    assert again.returncode == 0, again.stdout + again.stderr


def test_goals_that_cannot_be_met_exit_with_their_reason(cell_up: Path) -> None:
    work = cell_up.parent
    unknown = cli("plan", "--goal", "feeder.flying", "--endpoints-file", str(cell_up), cwd=work)
    assert unknown.returncode == 2
    assert "unknown goal 'feeder.flying'" in unknown.stderr and "feeder.pushed" in unknown.stderr
    unreachable = cli("run", "--goal", "feeder.full", "--endpoints-file", str(cell_up), cwd=work)
    assert unreachable.returncode == 1
    assert "no skill achieves feeder.full" in unreachable.stderr and "Feeder.Push" in unreachable.stderr


class CellRunWeb:
    """``cell run --web --port 0`` as a process; its printed lines arrive on a queue."""

    def __init__(self, cell_up: Path, *extra: str) -> None:
        env = {**os.environ, "PYTHONPATH": str(ROOT), "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen([sys.executable, "-m", "opcua_skills", "cell", "run", str(CELL), "--web",
                                      "--port", "0", "--no-live", *extra], cwd=cell_up.parent, env=env,
                                     stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: queue.Queue[str] = queue.Queue()
        self.seen: list[str] = []
        self.errors: list[str] = []
        assert self.proc.stdout is not None and self.proc.stderr is not None
        # one reader per pipe, to their end: nothing else reads them (communicate() would take
        # the last lines from under the reader)
        self.readers = [threading.Thread(target=lambda: [self.lines.put(ln) for ln in self.proc.stdout or []],
                                         daemon=True),
                        threading.Thread(target=lambda: self.errors.extend(self.proc.stderr or []), daemon=True)]
        for reader in self.readers:
            reader.start()
        self.url = self.wait_for("dashboard at ").split()[-1]

    def wait_for(self, start: str, timeout: float = 20) -> str:
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self.lines.get(timeout=max(0.01, deadline - time.monotonic()))
            except queue.Empty:
                raise AssertionError(f"no line {start!r} within {timeout} s; printed: {self.seen}") from None
            self.seen.append(line)
            if line.startswith(start) or start in line:
                return line.strip()

    def api(self, path: str, body: dict[str, object] | None = None) -> tuple[int, dict[str, object]]:
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path.lstrip("/"), data=data, method="GET" if body is None else "POST",
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=5) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as exc:
            return exc.code, json.loads(exc.read())

    def interrupt(self) -> tuple[int, str, str]:
        self.proc.send_signal(signal.SIGINT)
        self.proc.wait(timeout=15)
        for reader in self.readers:
            reader.join(timeout=5)
        while not self.lines.empty():
            self.seen.append(self.lines.get())
        return self.proc.returncode, "".join(self.seen), "".join(self.errors)


def test_cell_run_web_serves_the_page_restarts_the_ended_task_on_post_and_ends_on_sigint(cell_up: Path) -> None:
    """The page is served; after the task ended it stays, and ``POST /api/task`` restarts the
    same task in the same process (open mode: the local user is an Admin, the dashboard binds
    loopback only); Ctrl-C then ends it with the last run's exit code (0: it succeeded)."""
    run = CellRunWeb(cell_up, "--operator-value", "4")
    try:
        with urllib.request.urlopen(run.url, timeout=5) as r:
            assert r.status == 200 and b"<title>opcua-skills dashboard</title>" in r.read()
        assert run.api("/api/session")[1]["secure"] is False
        run.wait_for("the dashboard stays at")  # the first run ended
        status, state = run.api("/api/state")
        assert status == 200 and state["tree"]["status"] == "SUCCESS"  # type: ignore[index]
        assert run.api("/api/task", {"command": "stop"})[0] == 409  # nothing runs to stop
        assert run.api("/api/task", {"command": "restart"}) == (200, {"ok": True})
        run.wait_for("local restarts the task (run 2)")
        run.wait_for("the dashboard stays at")  # the second run ended too
        assert run.api("/api/state")[1]["tree"]["status"] == "SUCCESS"  # type: ignore[index]
    finally:
        code, out, err = run.interrupt()
    assert code == 0, out + err
    assert out.count("SUCCESS") >= 2 and "Traceback" not in err


def test_cell_run_web_interrupted_while_the_task_runs_exits_130(cell_up: Path) -> None:
    """Nobody answers the Desk's request; Ctrl-C halts the running task and ends the process
    with 130 (interrupted), the dashboard's port closed."""
    run = CellRunWeb(cell_up)
    try:
        deadline = time.monotonic() + 15
        while not any(d.get("panel", {}).get("waiting") for d in run.api("/api/state")[1]["devices"]):  # type: ignore[union-attr, attr-defined]
            assert time.monotonic() < deadline, "the Desk never asked"
            time.sleep(0.1)
    finally:
        code, out, err = run.interrupt()
    assert code == 130, out + err
    assert "Traceback" not in err
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(run.url, timeout=2)


def test_cell_run_web_says_nobody_answered_and_a_restarted_run_still_halts_cleanly_on_sigint(cell_up: Path) -> None:
    """An unanswered request cancelled by ``--operator-timeout`` is told as such on the page (the
    panel's own reason for a Cancel says the operator declined, which nobody did); the task that
    failed so is restarted on ``POST /api/task`` and asks again; Ctrl-C during that second run
    halts it like the first (exit 130, the tree halted). Before, the page's linger had removed
    the signal handlers, and the second run died of a KeyboardInterrupt instead."""
    # 3 s: the SIGINT must reach the second run before its own request times out (on a loaded
    # machine 1 s was not always enough, and that run then ended by itself before the signal)
    run = CellRunWeb(cell_up, "--operator-timeout", "3")
    try:
        run.wait_for("the dashboard stays at")
        task = run.api("/api/state")[1]["task"]
        assert task["last"]["ok"] is False  # type: ignore[index]
        assert "nobody answered Desk within 3 s, so the request was cancelled" in task["last"]["text"]  # type: ignore[index]
        assert run.api("/api/task", {"command": "restart"})[0] == 200
        run.wait_for("local restarts the task (run 2)")
        run.wait_for("Desk waits for an operator")  # asked again
    finally:
        code, out, err = run.interrupt()
    assert code == 130, out + err
    assert "interrupted: the tree was halted" in out and "Traceback" not in err
