"""Discovery server, registration, FindServers, and the browse/run command line."""

from __future__ import annotations

import asyncio
import json
import sys
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
import pytest_asyncio

from opcua_skills.client import Module
from opcua_skills.client.discovery import DiscoveryServer, find_endpoints, register_forever
from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio(loop_scope="module")


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def lds(station: DeviceServer) -> AsyncIterator[DiscoveryServer]:
    async with DiscoveryServer() as server:
        task = asyncio.create_task(register_forever(station, server.endpoint, period=0.5))
        async with asyncio.timeout(10):
            while not server.registered():
                await asyncio.sleep(0.05)
        yield server
        task.cancel()
        await asyncio.gather(task, return_exceptions=True)


async def test_find_endpoints_returns_registered_devices(lds: DiscoveryServer, station: DeviceServer) -> None:
    assert "urn:opcua-skills:Station" in lds.registered()
    assert await find_endpoints(lds.endpoint) == [station.endpoint]


async def test_module_connects_through_discovery(lds: DiscoveryServer) -> None:
    async with Module.connect(discovery=lds.endpoint) as module:
        assert "Station.Move" in module.skills
        assert (await module.run(module.skill("Station.Count"), timeout=10)).ok


async def _cli(*args: str) -> tuple[int, str]:
    proc = await asyncio.create_subprocess_exec(sys.executable, "-m", "opcua_skills.cli", *args,
                                                stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    out, err = await asyncio.wait_for(proc.communicate(), 40)
    assert proc.returncode is not None
    return proc.returncode, out.decode() + err.decode()


async def test_cli_browse_text_and_json(station: DeviceServer) -> None:
    code, text = await _cli("browse", station.endpoint)
    assert code == 0, text
    assert "device Station" in text and "skill Move" in text and "Positioning <- realized by Move" in text
    assert "parameter Target: Double mm 0..100" in text
    code, out = await _cli("browse", station.endpoint, "--json")
    assert code == 0, out
    data = json.loads(out)
    move = next(s for s in data[0]["skills"] if s["name"] == "Move")
    assert move["pre"][0]["predicate"] == "station.target_set"
    assert move["parameters"][0]["range"] == [0.0, 100.0]


async def test_cli_run_xml_tree(station: DeviceServer, tmp_path: Path) -> None:
    tree = tmp_path / "tree.xml"
    tree.write_text("""<root BTCPP_format="4"><BehaviorTree ID="MainTree">
      <Fallback><Station.Fail/><Station.Move Target="9" Duration="0.05"/></Fallback>
      </BehaviorTree></root>""")
    code, out = await _cli("run", str(tree), "--endpoint", station.endpoint, "--timeout", "20")
    assert code == 0, out
    assert "SUCCESS" in out and "Fail always fails" in out
