"""``cell up --shared`` and ``--processes N`` (issue 19, item 1): a cell's devices on one shared
server, or spread over N processes of one shared server each, and nothing changes for a client
but the endpoints: each device keeps its namespace, objects and journal; the orchestrator opens
one connection per server and runs a skill of every device."""

from __future__ import annotations

from pathlib import Path

import pytest
from cli_rig import ROOT, cell_up

from opcua_skills.bt import Parallel
from opcua_skills.client import Module
from opcua_skills.client.endpoints import read_endpoints_file

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(150)]

STATION = (ROOT / "opcua_skills" / "devices" / "station.yaml").read_text()


def write_cell(folder: Path, n: int) -> Path:
    entries = []
    for i in range(n):
        (folder / f"st{i}.yaml").write_text(STATION.replace("device: Station", f"device: St{i}"))
        entries.append(f"  - {{file: st{i}.yaml}}")
    cell = folder / "cell.yaml"
    cell.write_text("cell: Line\ndevices:\n" + "\n".join(entries) + "\ntask: {goals: [st0.no_error]}\n")
    return cell


@pytest.mark.parametrize(("option", "servers"), [(["--shared"], 1), (["--processes", "2"], 2)])
async def test_cell_up_places_devices_on_shared_servers_and_a_task_runs_over_them(
        tmp_path: Path, option: list[str], servers: int) -> None:
    cell = write_cell(tmp_path, 3)
    with cell_up(cell, "Line", tmp_path, *option) as file:
        endpoints = read_endpoints_file(file)
        assert len(endpoints) == servers
        async with Module.connect(endpoints) as module:
            assert len(module.connections) == servers
            assert sorted(module.devices) == ["St0", "St1", "St2"]
            uris = {d.connection.namespaces[d.nodes.root.NamespaceIndex] for d in module.devices.values()}
            assert len(uris) == 3  # each device its own namespace
            tree = Parallel("All", [module.skill(f"St{i}.Count", Duration=0.1) for i in range(3)],
                            success_threshold=-1, failure_threshold=1)
            result = await module.run(tree, timeout=30)
            assert result.ok, result
    for i in range(3):  # each device its own journal
        assert '"Count"' in (tmp_path / "state" / f"St{i}" / "journal.jsonl").read_text()
