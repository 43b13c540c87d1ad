"""Round trips on the command line with a cell a user writes (tests/fixtures/feeder_cell).

``cell up`` serves the cell on free ports and writes its endpoints file; one option
(``--endpoints-file``) is all ``cell run``, ``plan``, ``run`` and ``browse`` need after it; what
``plan``, ``run --goal`` and ``cell run`` write, ``run`` runs again (SUCCESS on live servers).
"""

from __future__ import annotations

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
