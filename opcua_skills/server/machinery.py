"""Every device presented as OPC UA for Machinery (OPC 40001-1) and Devices (DI, OPC 10000-100)
clients look for it, beside our own DeviceType (which stays where it is):

- ``Objects/Machines`` (Machinery) and ``Objects/DeviceSet`` (DI) organize ``Objects/<Device>``;
- ``<Device>/Identification`` (DI's browse name) of ``MachineIdentificationType``: Manufacturer,
  Model, SerialNumber, SoftwareRevision and ProductInstanceUri from the device file's
  ``identification`` (ProductInstanceUri by default ``urn:<manufacturer>:<model>:<serial>``);
- ``<Device>/MachineryItemState`` of ``MachineryItemState_StateMachineType``, following the
  device: OutOfService while one of its alarms is active, Executing while a skill is active,
  NotExecuting otherwise, NotAvailable once the device stops.

The OPC Foundation's DI and Machinery NodeSets (``nodesets/``, MIT-licensed, headers intact) are
imported once per server.
"""

from __future__ import annotations

import logging
from datetime import UTC, datetime
from pathlib import Path

from asyncua import Node, ua

from ..version import __version__
from .hosted import HostedDevice

__all__ = ["DI_URI", "MACHINERY_URI", "MachineryItemState", "present_as_machine"]

NODESETS = Path(__file__).resolve().parent.parent / "nodesets"
DI_URI = "http://opcfoundation.org/UA/DI/"
MACHINERY_URI = "http://opcfoundation.org/UA/Machinery/"

#: MachineryItemState_StateMachineType's states (Machinery 1.03, 12.2): name -> NodeId number
ITEM_STATES = {"NotAvailable": 5005, "OutOfService": 5004, "NotExecuting": 5007, "Executing": 5006}
_MACHINES, _ITEM_STATE_TYPE, _IDENTIFICATION_TYPE = 1001, 1002, 1012
_DEVICE_SET = 5001


class _QuietImport(logging.Filter):
    """asyncua's XML import warns that DI's OptionSet DataTypes are no structures (they are not:
    it imports them right), once per server; drop that noise."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "but we could not find out if this is a struct" not in str(record.msg)


logging.getLogger("asyncua.common.xmlimporter").addFilter(_QuietImport())


async def _namespaces(device: HostedDevice) -> tuple[int, int]:
    """(DI, Machinery) namespace indexes, importing the NodeSets the first time on this server."""
    server = device.server
    if MACHINERY_URI not in await server.get_namespace_array():
        await server.import_xml(str(NODESETS / "Opc.Ua.Di.NodeSet2.xml"))
        await server.import_xml(str(NODESETS / "Opc.Ua.Machinery.NodeSet2.xml"))
    return (int(await server.get_namespace_index(DI_URI)), int(await server.get_namespace_index(MACHINERY_URI)))


class MachineryItemState:
    """The device's MachineryItemState; ``follow`` publishes the state the device is in now.

    ``current_state`` and ``current_state_id``: its ``CurrentState`` and ``CurrentState/Id``
    variables, browsed once, so that following a change is two writes."""

    def __init__(self, device: HostedDevice, node: Node, machinery_ns: int, current_state: ua.NodeId,
                 current_state_id: ua.NodeId) -> None:
        self.device, self.node, self.ns = device, node, machinery_ns
        self.current_state, self.current_state_id = current_state, current_state_id
        self.current: str | None = None
        self._writes: dict[str, list[tuple[ua.NodeId, ua.Variant]]] = {}  # per state, made once

    def state_now(self) -> str:
        if any(alarm.active for alarm in self.device.alarms.alarms.values()):
            return "OutOfService"
        if any(skill.state.is_active for skill in self.device.skills.values()):
            return "Executing"
        return "NotExecuting"

    async def follow(self, state: str | None = None) -> None:
        state = state or self.state_now()
        if state == self.current:
            return
        self.current = state
        writes = self._writes.get(state)
        if writes is None:
            writes = self._writes[state] = [
                (self.current_state, ua.Variant(ua.LocalizedText(state), ua.VariantType.LocalizedText)),
                (self.current_state_id, ua.Variant(ua.NodeId(ITEM_STATES[state], self.ns), ua.VariantType.NodeId)),
            ]
        await self.device.write_many(writes, datetime.now(UTC))


async def present_as_machine(device: HostedDevice) -> MachineryItemState:
    """Add the device's Machinery and DI presentation (see the module docstring)."""
    server, spec = device.server, device.spec
    di, machinery = await _namespaces(device)
    root = server.get_node(device.nodes.root)
    for folder in (ua.NodeId(_MACHINES, machinery), ua.NodeId(_DEVICE_SET, di)):
        await server.get_node(folder).add_reference(root.nodeid, ua.ObjectIds.Organizes)
    ident = spec.identification
    model = ident.model or spec.driver
    serial = ident.serial_number or spec.device
    node = await root.add_object(ua.NodeId(f"{device.name}.MachineIdentification", device.idx),
                                 ua.QualifiedName("Identification", di),
                                 objecttype=ua.NodeId(_IDENTIFICATION_TYPE, machinery), instantiate_optional=False)
    software = ident.software_revision or __version__
    uri = ident.product_instance_uri or f"urn:{ident.manufacturer}:{model}:{serial}".replace(" ", "-")
    for name, value in (("Manufacturer", ua.Variant(ua.LocalizedText(ident.manufacturer), ua.VariantType.LocalizedText)),
                        ("Model", ua.Variant(ua.LocalizedText(model), ua.VariantType.LocalizedText)),
                        ("SerialNumber", ua.Variant(serial, ua.VariantType.String)),
                        ("SoftwareRevision", ua.Variant(software, ua.VariantType.String)),
                        ("ProductInstanceUri", ua.Variant(uri, ua.VariantType.String))):
        try:  # the mandatory ones are instantiated with the type (asyncua follows its interfaces)
            child = await node.get_child(f"{di}:{name}")
        except ua.uaerrors.BadNoMatch:
            await node.add_property(ua.NodeId(f"{device.name}.MachineIdentification.{name}", device.idx),
                                    ua.QualifiedName(name, di), value)
        else:
            await server.write_attribute_value(child.nodeid, ua.DataValue(value))
    state_node = await root.add_object(ua.NodeId(f"{device.name}.MachineryItemState", device.idx),
                                       ua.QualifiedName("MachineryItemState", machinery),
                                       objecttype=ua.NodeId(_ITEM_STATE_TYPE, machinery), instantiate_optional=False)
    current = await state_node.get_child("0:CurrentState")
    state = MachineryItemState(device, state_node, machinery, current.nodeid, (await current.get_child("0:Id")).nodeid)
    await state.follow()
    return state
