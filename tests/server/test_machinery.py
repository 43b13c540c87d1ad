"""Machinery (OPC 40001-1) and DI presentation: a Machinery client finds the device under
Objects/Machines and DeviceSet, identifies it by its MachineIdentification, and reads its
MachineryItemState follow the device's skills and alarms."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from asyncua import Client, Node, ua

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.server.machinery import DI_URI, ITEM_STATES, MACHINERY_URI

pytestmark = pytest.mark.asyncio(loop_scope="module")


async def machine(client: Client) -> tuple[Node, int, int]:
    di = await client.get_namespace_index(DI_URI)
    m = await client.get_namespace_index(MACHINERY_URI)
    machines = await client.nodes.objects.get_child(f"{m}:Machines")
    found = await machines.get_referenced_nodes(ua.ObjectIds.Organizes)
    names = {(await n.read_browse_name()).Name: n for n in found}
    return names["Station"], di, m


async def test_the_device_is_found_under_machines_and_device_set(client: Client, station: DeviceServer) -> None:
    node, di, _m = await machine(client)
    assert node.nodeid == station.nodes.root
    device_set = await client.nodes.objects.get_child(f"{di}:DeviceSet")
    assert station.nodes.root in [n.nodeid for n in await device_set.get_referenced_nodes(ua.ObjectIds.Organizes)]


async def test_machine_identification_comes_from_the_device_file(client: Client) -> None:
    node, di, m = await machine(client)
    ident = await node.get_child(f"{di}:Identification")
    assert await ident.read_type_definition() == ua.NodeId(1012, m)  # MachineIdentificationType
    values = {name: await (await ident.get_child(f"{di}:{name}")).read_value()
              for name in ("Manufacturer", "Model", "SerialNumber", "ProductInstanceUri", "SoftwareRevision")}
    assert values["Manufacturer"].Text == "opcua-skills" and values["Model"].Text == "TestDouble-1"
    assert values["SerialNumber"] == "TD-0001"
    assert values["ProductInstanceUri"] == "urn:opcua-skills:TestDouble-1:TD-0001"


async def item_state(client: Client) -> str:
    node, _di, m = await machine(client)
    current = await node.get_child([f"{m}:MachineryItemState", "0:CurrentState"])
    text = (await current.read_value()).Text
    assert await (await current.get_child("0:Id")).read_value() == ua.NodeId(ITEM_STATES[text], m)
    return str(text)


async def wait_item_state(client: Client, state: str) -> None:
    for _ in range(300):
        if await item_state(client) == state:
            return
        await asyncio.sleep(0.01)
    raise AssertionError(f"{await item_state(client)} != {state}")


async def test_machinery_item_state_follows_skills_and_alarms(client: Client, station: DeviceServer) -> None:
    await wait_item_state(client, "NotExecuting")
    move = client.get_node(station.nodes.skills["Move"].root)
    await move.call_method("0:Start", ua.Variant(40.0, ua.VariantType.Double), ua.Variant(0.5, ua.VariantType.Double))
    await wait_item_state(client, "Executing")
    methods = client.get_node(station.nodes.methods_folder)
    await methods.call_method(station.nodes.methods["SetError"], ua.Variant(True, ua.VariantType.Boolean))
    await wait_item_state(client, "OutOfService")  # the Fault alarm is active
    await methods.call_method(station.nodes.methods["SetError"], ua.Variant(False, ua.VariantType.Boolean))
    await wait_item_state(client, "NotExecuting")  # the invariant stopped Move
    await move.call_method("0:Reset")


async def test_a_stopped_device_is_not_available(devices_dir: Path) -> None:
    device = DeviceServer(load_device(devices_dir / "station.yaml"), journal=None)
    await device.start()
    assert device.machinery_state is not None and device.machinery_state.current == "NotExecuting"
    await device.stop()
    assert device.machinery_state.current == "NotAvailable"
