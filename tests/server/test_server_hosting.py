"""Several devices in one process: each on its own server, or all on one shared server."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import Any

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


async def subtree(host: ServerHost, root: ua.NodeId) -> dict[str, Any]:
    """Every node under ``root`` by its id relative to root: attributes (but NodeId and the root's
    BrowseName, without timestamps) and references."""
    nodes = host.server.iserver.aspace._nodes
    prefix = str(root.Identifier)

    def rel(nid: ua.NodeId) -> Any:
        ident = nid.Identifier
        return ident[len(prefix):] if isinstance(ident, str) and ident.startswith(prefix) else nid

    out: dict[str, Any] = {}
    for nid, data in nodes.items():
        if isinstance(nid.Identifier, str) and (nid == root or nid.Identifier.startswith(prefix + ".")):
            attrs = {a: (av.value.Value, av.value.StatusCode) for a, av in data.attributes.items()  # not the times
                     if a != ua.AttributeIds.NodeId and not (nid == root and a == ua.AttributeIds.BrowseName)}
            refs = sorted((str(r.ReferenceTypeId), str(rel(r.NodeId)), r.IsForward,
                           "root" if r.NodeId == root else str(r.BrowseName)) for r in data.references)
            out[rel(nid)] = (attrs, refs)
    return out


async def test_an_instance_from_a_recorded_template_equals_asyncuas_own() -> None:
    from asyncua.common.instantiate_util import instantiate as asyncua_instantiate

    from opcua_skills.server.templates import instantiate

    host = ServerHost("Templates")
    await host.init()
    server = host.server
    idx = await server.register_namespace("urn:test:templates")
    skill_type = server.get_node(ua.NodeId("SkillType", host.types_idx))
    objects = server.nodes.objects
    ids = [ua.NodeId(f"T{i}", idx) for i in range(3)]
    await asyncua_instantiate(objects, skill_type, nodeid=ids[0], bname=ua.QualifiedName("T0", idx),
                              instantiate_optional=False)
    for i in (1, 2):  # the first is made by asyncua and recorded, the second from the template
        await instantiate(server, objects, skill_type, ids[i], ua.QualifiedName(f"T{i}", idx))
    trees = [await subtree(host, nid) for nid in ids]
    assert len(trees[0]) > 30
    assert trees[0] == trees[1] == trees[2]
    names = {str(r.BrowseName) for r in server.iserver.aspace._nodes[objects.nodeid].references}
    assert {f"QualifiedName(NamespaceIndex={idx}, Name='T{i}')" for i in range(3)} <= names


async def test_a_rename_on_one_server_never_shows_on_another_in_the_same_process() -> None:
    """server/nodestore.py shares repeated ReferenceDescriptions (a child's to its parent) within a
    server only: asyncua renames them in place when their target is renamed."""
    status, state = ua.NodeId(ua.ObjectIds.Server_ServerStatus), ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)
    one, other = ServerHost("RenameOne"), ServerHost("RenameOther")

    def parent_name(host: ServerHost) -> str:
        refs = host.server.iserver.aspace._nodes[state].references
        return next(r.DisplayName.Text for r in refs if not r.IsForward and r.NodeId == status)

    try:
        await one.init()
        await other.init()
        await one.server.write_attribute_value(status, ua.DataValue(ua.Variant(ua.LocalizedText("Renamed"))),
                                               ua.AttributeIds.DisplayName)
        assert (parent_name(one), parent_name(other)) == ("Renamed", "ServerStatus")
    finally:
        await one.stop()
        await other.stop()
