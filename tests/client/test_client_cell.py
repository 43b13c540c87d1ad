"""The cell runner on a cell a user writes (tests/fixtures/feeder_cell): no paper device in it.

A feeder (test double) and an operator desk that publishes the operator-panel contract under its
own names; the task is planned from the cell's goals or loaded from its tree file, its fixed
parameters are written with the types the servers declare (Int32, String), the desk's answer
reaches the feeder through the data flow, and a second run asks the operator again.
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from pathlib import Path

import pytest
import pytest_asyncio

from opcua_skills.client import Module
from opcua_skills.client.cell import CellRunOptions, TaskError, run_cell, task_tree
from opcua_skills.client.goals import UnknownGoal, UnreachableGoal
from opcua_skills.model import CellSpec, load_cell
from opcua_skills.server import DeviceServer

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(60)]

CELL_DIR = Path(__file__).resolve().parents[1] / "fixtures" / "feeder_cell"


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def served() -> AsyncIterator[dict[str, DeviceServer]]:
    _cell, specs = load_cell(CELL_DIR / "cell.yaml")
    servers = {s.device: DeviceServer(s, journal=None) for s in specs}
    for server in servers.values():
        await server.start()
    yield servers
    for server in servers.values():
        await server.stop()


def endpoints(served: dict[str, DeviceServer]) -> list[str]:
    return [s.endpoint for s in served.values()]


def options(tmp_path: Path, **kw: object) -> CellRunOptions:
    lines: list[str] = []
    return CellRunOptions(live=False, output=tmp_path, say=lines.append, timeout=20.0, **kw)  # type: ignore[arg-type]


async def test_goals_task_runs_with_typed_parameters_and_the_operator_found_by_contract(
        served: dict[str, DeviceServer], tmp_path: Path) -> None:
    cell, _ = load_cell(CELL_DIR / "cell.yaml")
    outcome = await run_cell(endpoints(served), cell, CELL_DIR / "cell.yaml", options(tmp_path, operator_value=3.0))
    assert outcome.ok, outcome.text()
    feeder = served["Feeder"]
    assert feeder.state["Pushes"] == 3
    assert feeder.state["Label"] == "batch-1"  # a String parameter, written as the server declares it
    assert feeder.state.values["Push.Force"] == 7  # an Int32 parameter, not forced to Double
    assert (tmp_path / "cell-tree.xml").read_text().startswith("<?xml")


async def test_a_second_run_asks_the_operator_again(served: dict[str, DeviceServer], tmp_path: Path) -> None:
    cell, _ = load_cell(CELL_DIR / "cell.yaml")
    outcome = await run_cell(endpoints(served), cell, CELL_DIR / "cell.yaml", options(tmp_path, operator_value=5.0))
    assert outcome.ok, outcome.text()
    assert served["Feeder"].state["Pushes"] == 5, "the answer of the earlier run was reused"


async def test_tree_task_runs_the_cells_xml_file(served: dict[str, DeviceServer], tmp_path: Path) -> None:
    cell, _ = load_cell(CELL_DIR / "tree-cell.yaml")
    outcome = await run_cell(endpoints(served), cell, CELL_DIR / "tree-cell.yaml", options(tmp_path))
    assert outcome.ok, outcome.text()
    assert served["Feeder"].state["Pushes"] == 2
    assert served["Feeder"].state.values["Push.Force"] == 3


async def test_operator_timeout_cancels_the_request_and_fails_the_task(
        served: dict[str, DeviceServer], tmp_path: Path) -> None:
    cell, _ = load_cell(CELL_DIR / "cell.yaml")
    outcome = await run_cell(endpoints(served), cell, CELL_DIR / "cell.yaml",
                             options(tmp_path, operator_timeout=0.3))
    assert not outcome.ok
    # the panel's own reason for the Cancel, and what happened: nobody answered (no one declined)
    assert "declined" in outcome.text()
    assert "nobody answered Desk within 0.3 s, so the request was cancelled" in outcome.text()
    assert not served["Desk"].state["Waiting"]


async def test_goals_that_cannot_be_met_say_so(served: dict[str, DeviceServer]) -> None:
    base, _ = load_cell(CELL_DIR / "cell.yaml")
    async with Module.connect(endpoints(served)) as module:
        unknown = base.model_copy(update={"task": base.task.model_copy(update={"goals": ["feeder.flying"]})})
        with pytest.raises(UnknownGoal, match=r"'feeder.flying'.*feeder\.count_set.*feeder\.pushed"):
            task_tree(module, unknown)
        by_name = base.model_copy(update={"task": base.task.model_copy(update={"goals": ["Feeder.Pushed"]})})
        tree, _bb = task_tree(module, by_name)  # a condition's browse name stands for its predicate
        assert tree.name == "FeederCell"


async def test_unreachable_goal_names_the_skills_considered(served: dict[str, DeviceServer]) -> None:
    from opcua_skills.client.goals import check_goals
    from opcua_skills.client.planning import ModuleFactory, module_library

    async with Module.connect(endpoints(served)) as module:
        library = module_library(module, ModuleFactory(module), live=False)
        with pytest.raises(UnreachableGoal, match=r"no skill achieves feeder.full.*considered: Desk.AskCount "
                                                  r"\(achieves feeder.count_set\), Feeder.PowerUp"):
            check_goals(module, ["feeder.full"], library)


async def test_a_cell_without_task_or_with_a_missing_parameter_is_an_error(served: dict[str, DeviceServer]) -> None:
    async with Module.connect(endpoints(served)) as module:
        with pytest.raises(TaskError, match="no task"):
            task_tree(module, CellSpec.model_validate({"cell": "C", "devices": []}))
        from opcua_skills.client.cell import write_task_parameters

        wrong = CellSpec.model_validate({"cell": "C", "devices": [],
                                         "task": {"parameters": {"Feeder.Push": {"Strength": 1}}}})
        with pytest.raises(TaskError, match="Feeder.Push has no parameter Strength"):
            await write_task_parameters(module, wrong)
