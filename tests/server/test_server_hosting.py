"""Several devices in one process: each on its own server, or all on one shared server."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from asyncua import Client, ua

from opcua_skills.model import DeviceSpec, load_device
from opcua_skills.server import DeviceServer, ServerHost

pytestmark = pytest.mark.asyncio(loop_scope="module")

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


def renamed(name: str) -> DeviceSpec:
    """The Station device under another name."""
    return load_device(DEVICES / "station.yaml").model_copy(update={"device": name})


async def count_runs(client: Client, device: str) -> int:
    t = await client.get_namespace_index("urn:opcua-skills:types")
    d = await client.get_namespace_index(f"urn:opcua-skills:{device}")
    skill = await client.nodes.objects.get_child([f"{d}:{device}", f"{t}:Skills", f"{d}:Count"])
    await skill.call_method(await skill.get_child("0:Start"), 0.0)
    state = await skill.get_child(f"{t}:StateCur")
    for _ in range(200):
        if await state.read_value() == 131072:
            break
        await asyncio.sleep(0.01)
    result = await skill.get_child(["0:FinalResultData", f"{d}:Count"])
    value = int(await result.read_value())
    await skill.call_method(await skill.get_child("0:Reset"))
    return value


async def test_two_devices_on_their_own_servers_in_one_process() -> None:
    a, b = DeviceServer(renamed("StationA")), DeviceServer(renamed("StationB"))
    async with a, b:
        assert a.endpoint != b.endpoint
        async with Client(a.endpoint) as ca, Client(b.endpoint) as cb:
            assert await count_runs(ca, "StationA") == 1
            assert await count_runs(cb, "StationB") == 1
            assert await count_runs(ca, "StationA") == 2


async def test_devices_share_one_server_with_a_namespace_each() -> None:
    host = ServerHost("Shared")
    a = DeviceServer(renamed("StationA"), shared=host)
    b = DeviceServer(renamed("StationB"), shared=host)
    await a.start()
    await b.start()
    await host.start()
    try:
        assert a.endpoint == b.endpoint == host.endpoint
        async with Client(host.endpoint) as c:
            uris = await c.get_namespace_array()
            assert "urn:opcua-skills:StationA" in uris and "urn:opcua-skills:StationB" in uris
            assert await count_runs(c, "StationA") == 1
            assert await count_runs(c, "StationB") == 1
            await constants_are_shared_and_a_write_changes_its_own_node_only(host, a, b, c)
    finally:
        await a.stop()
        await b.stop()
        await host.stop()


async def constants_are_shared_and_a_write_changes_its_own_node_only(host: ServerHost, a: DeviceServer,
                                                                     b: DeviceServer, client: Client) -> None:
    """server/nodestore.py: both devices' Priority properties hold one DataValue per constant
    attribute (WriteMask, DataType, DisplayName); a write changes that node only."""
    pa, pb = (ua.NodeId(f"{d.name}.Skills.Count.Priority", d.idx) for d in (a, b))
    nodes = host.server.iserver.aspace._nodes
    attrs = (ua.AttributeIds.WriteMask, ua.AttributeIds.DataType, ua.AttributeIds.DisplayName)
    assert all(nodes[pa].attributes[at].value is nodes[pb].attributes[at].value for at in attrs)
    await host.server.write_attribute_value(pa, ua.DataValue(ua.Variant(ua.LocalizedText("P"))),
                                            ua.AttributeIds.DisplayName)
    assert [(await client.get_node(n).read_display_name()).Text for n in (pa, pb)] == ["P", "Priority"]
