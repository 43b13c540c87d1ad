"""A device's address space built from its spec (docs/wire-contract.md): nodes only, no behaviour.

``build_address_space(server, spec, idx, types_idx)`` creates ``Objects/<Device>`` of our
``DeviceType`` in namespace ``idx`` - identification, state variables, conditions, skills (of
``SkillType``, with ParameterSet, FinalResultData, the mirrored conditions and Start's
InputArguments), capabilities with their ``IsRealizedBy`` references and the device methods -
and returns where everything is (:class:`~opcua_skills.codec.DeviceNodes`). Every NodeId is
the stable string ``<Device>.<path>``. Method handlers, write guards and authorization are the
``DeviceServer``'s to bind afterwards.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable
from datetime import UTC, datetime
from typing import Any

from asyncua import Node, Server, ua

from ..codec import DeviceNodes, SkillNodes, argument, data_type_id, eu_information, eu_range, variant
from ..contract import CONDITION_FOLDERS, REQUIRED_PROPERTY, UNSET_PROPERTY
from ..model import DeviceSpec, ParameterSpec, RangedSpec, SkillSpec, ValueSpec
from ..statemachine import State
from .templates import instantiate
from .typemodel import harmonized_transitions, state_node_id, transition_node_id

__all__ = ["build_address_space"]

MIN_DATETIME = datetime(1601, 1, 1, tzinfo=UTC)  # Part 6 5.2.2.5: the earliest DateTime, "no time"


def _node_ids(ids: Iterable[ua.NodeId]) -> ua.Variant:
    return ua.Variant(list(ids), ua.VariantType.NodeId, is_array=True)


class _QuietInstantiation(logging.Filter):
    """Instantiating a variable of our ConditionVariableType makes asyncua warn that the type has
    no AccessLevel (VariableTypes have none); the instance gets its defaults, so drop the noise."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not str(record.msg).startswith("Instantiate: while copying attributes")


logging.getLogger("asyncua.common.copy_node_util").addFilter(_QuietInstantiation())


async def build_address_space(server: Server, spec: DeviceSpec, idx: int, types_idx: int,
                              software_revision: str) -> DeviceNodes:
    """Create the device's nodes (see the module docstring); the values are the spec's initial ones."""
    return await _Builder(server, spec, idx, types_idx).build(software_revision)


class _Builder:
    def __init__(self, server: Server, spec: DeviceSpec, idx: int, types_idx: int) -> None:
        self.server, self.spec, self.idx, self.types_idx = server, spec, idx, types_idx
        self.name = spec.device

    def nid(self, path: str) -> ua.NodeId:
        return ua.NodeId(f"{self.name}.{path}" if path else self.name, self.idx)

    def qn(self, name: str) -> ua.QualifiedName:
        return ua.QualifiedName(name, self.idx)

    def type_node(self, name: str) -> ua.NodeId:
        return ua.NodeId(name, self.types_idx)

    async def write(self, nid: ua.NodeId, value: ua.Variant) -> None:
        await self.server.write_attribute_value(nid, ua.DataValue(value))

    async def describe(self, node: Node, description: str) -> None:
        if description:
            await node.write_attribute(ua.AttributeIds.Description, ua.DataValue(ua.Variant(ua.LocalizedText(description))))

    async def build(self, software_revision: str) -> DeviceNodes:
        server, spec = self.server, self.spec
        root = server.get_node(await instantiate(server, server.nodes.objects, server.get_node(
            self.type_node("DeviceType")), self.nid(""), self.qn(self.name)))
        nodes = DeviceNodes(root.nodeid, self.nid("LastRefusal"), self.nid("Methods"))
        await self.write(self.nid("LastRefusal"), ua.Variant("", ua.VariantType.String))
        ident = spec.identification
        for prop, value in (("Manufacturer", ident.manufacturer), ("Model", ident.model or spec.driver),
                            ("SerialNumber", ident.serial_number or self.name),
                            ("SoftwareRevision", ident.software_revision or software_revision)):
            await self.write(self.nid(f"Identification.{prop}"), ua.Variant(value, ua.VariantType.String))
        state_folder = server.get_node(self.nid("State"))
        for name, var in spec.state.items():
            node = await self.value(state_folder, f"State.{name}", name, var, var.initial, var.writable)
            nodes.state[name] = node.nodeid
        cond_folder = server.get_node(self.nid("Conditions"))
        for cname in spec.conditions:
            nodes.conditions[cname] = await self.condition(cond_folder, f"Conditions.{cname}", cname)
        for sname, sspec in spec.skills.items():
            nodes.skills[sname] = await self.skill(sname, sspec)
        for capname, cap in spec.capabilities.items():
            cnode = server.get_node(await instantiate(
                server, server.get_node(self.nid("Capabilities")), server.get_node(self.type_node("CapabilityType")),
                self.nid(f"Capabilities.{capname}"), self.qn(capname)))
            await self.write(self.nid(f"Capabilities.{capname}.Description"),
                             ua.Variant(cap.description, ua.VariantType.String))
            for sname in cap.realized_by:
                await cnode.add_reference(nodes.skills[sname].root, self.type_node("IsRealizedBy"), True,
                                          bidirectional=True)
            nodes.capabilities[capname] = cnode.nodeid
        methods = server.get_node(self.nid("Methods"))
        for mname, mspec in spec.methods.items():
            args = [argument(n, s) for n, s in mspec.inputs.items()]
            node = await methods.add_method(self.nid(f"Methods.{mname}"), self.qn(mname), None, args, [])
            if args:
                await self.arguments_array(await node.get_child("0:InputArguments"))
            nodes.methods[mname] = node.nodeid
        return nodes

    async def value(self, parent: Node, path: str, name: str, spec: ValueSpec, value: Any, writable: bool) -> Node:
        """A typed variable with its EngineeringUnits and EURange (and a parameter's properties)."""
        node = await parent.add_variable(self.nid(path), self.qn(name), variant(spec, value), datatype=data_type_id(spec))
        if spec.length is not None:
            await node.write_value_rank(1)
            await node.write_array_dimensions([spec.length])
        if writable:
            await node.set_writable(True)
        await self.describe(node, spec.description)
        if spec.unit:
            await node.add_property(self.nid(f"{path}.EngineeringUnits"), ua.QualifiedName("EngineeringUnits", 0),
                                    eu_information(spec.unit))
        rng = eu_range(spec) if isinstance(spec, RangedSpec) else None
        if rng is not None:
            await node.add_property(self.nid(f"{path}.EURange"), ua.QualifiedName("EURange", 0), rng)
        if isinstance(spec, ParameterSpec):
            await self.parameter_properties(node, path, spec)
        return node

    async def parameter_properties(self, node: Node, path: str, spec: ParameterSpec) -> None:
        """What a client must know to start the skill: Required, and Unset where declared."""
        await node.delete_reference(ua.NodeId(ua.ObjectIds.BaseDataVariableType), ua.ObjectIds.HasTypeDefinition)
        await node.add_reference(self.type_node("SkillParameterType"), ua.ObjectIds.HasTypeDefinition)
        await node.add_property(self.nid(f"{path}.{REQUIRED_PROPERTY}"), ua.QualifiedName(REQUIRED_PROPERTY, self.types_idx),
                                ua.Variant(spec.required, ua.VariantType.Boolean))
        if spec.unset is not None:
            await node.add_property(self.nid(f"{path}.{UNSET_PROPERTY}"), ua.QualifiedName(UNSET_PROPERTY, self.types_idx),
                                    variant(spec, spec.unset), datatype=data_type_id(spec))

    async def condition(self, parent: Node, path: str, cname: str) -> ua.NodeId:
        node = self.server.get_node(await instantiate(
            self.server, parent, self.server.get_node(self.type_node("ConditionVariableType")), self.nid(path),
            self.qn(cname)))
        cond = self.spec.conditions[cname]
        await self.write(node.nodeid, ua.Variant(False, ua.VariantType.Boolean))
        for prop, value in (("Expression", cond.expr), ("Predicate", self.spec.predicate(cname))):
            await self.write(self.nid(f"{path}.{prop}"), ua.Variant(value, ua.VariantType.String))
        await self.describe(node, cond.description)
        return node.nodeid

    async def skill(self, sname: str, sspec: SkillSpec) -> SkillNodes:
        server = self.server
        root = self.nid(f"Skills.{sname}")
        await instantiate(server, server.get_node(self.nid("Skills")), server.get_node(self.type_node("SkillType")),
                          root, self.qn(sname))
        await self.describe(server.get_node(root), sspec.description)
        await self.write(self.nid(f"Skills.{sname}.Priority"), ua.Variant(sspec.priority, ua.VariantType.Int32))
        await self.write(self.nid(f"Skills.{sname}.Cost"), ua.Variant(float(sspec.cost), ua.VariantType.Double))
        await self.program_properties(sname)
        nodes = SkillNodes.under(root)
        pset = server.get_node(self.nid(f"Skills.{sname}.ParameterSet"))
        for pname, pspec in sspec.parameters.items():
            node = await self.value(pset, f"Skills.{sname}.ParameterSet.{pname}", pname, pspec, pspec.default, True)
            nodes.parameters[pname] = node.nodeid
        frd = server.get_node(self.nid(f"Skills.{sname}.FinalResultData"))
        for rname, rspec in sspec.results.items():
            node = await self.value(frd, f"Skills.{sname}.FinalResultData.{rname}", rname, rspec, rspec.zero(), False)
            nodes.results[rname] = node.nodeid
        for kind, folder in CONDITION_FOLDERS.items():
            parent = server.get_node(self.nid(f"Skills.{sname}.{folder}"))
            for cname in getattr(sspec, kind):
                nodes.conditions[kind][cname] = await self.condition(parent, f"Skills.{sname}.{folder}.{cname}", cname)
        args = [argument(n, p) for n, p in sspec.parameters.items()]
        if args:
            prop = await server.get_node(nodes.methods["Start"]).add_property(
                self.nid(f"Skills.{sname}.Start.InputArguments"), ua.QualifiedName("InputArguments", 0),
                ua.Variant(args, ua.VariantType.ExtensionObject))
            await self.arguments_array(prop)
        return nodes

    @staticmethod
    async def arguments_array(prop: Node) -> None:
        """InputArguments is a one-dimensional array of Argument (asyncua leaves ValueRank 0)."""
        await prop.write_value_rank(ua.ValueRank.OneDimension)
        await prop.write_array_dimensions([0])

    async def program_properties(self, sname: str) -> None:
        """ProgramStateMachineType's mandatory properties, the harmonized states and transitions
        (asyncua's XML export mangles NodeId arrays, so they are written here, not in the type),
        and LastTransition before the first one (empty text, the null NodeId, number 0, OPC UA's
        minimum DateTime)."""
        root, t = f"Skills.{sname}", self.types_idx
        for path, value in (("Deletable", ua.Variant(False, ua.VariantType.Boolean)),
                            ("AutoDelete", ua.Variant(False, ua.VariantType.Boolean)),
                            ("RecycleCount", ua.Variant(0, ua.VariantType.Int32)),
                            ("Result", ua.Variant("None", ua.VariantType.String)),
                            ("FailureReason", ua.Variant("", ua.VariantType.String)),
                            ("LastRefusal", ua.Variant("", ua.VariantType.String)),
                            ("ExecutionState.AvailableStates", _node_ids(state_node_id(t, s) for s in State)),
                            ("ExecutionState.AvailableTransitions",
                             _node_ids(transition_node_id(t, s, g) for s, g in harmonized_transitions())),
                            ("LastTransition", ua.Variant(ua.LocalizedText(""), ua.VariantType.LocalizedText)),
                            ("LastTransition.Id", ua.Variant(ua.NodeId(), ua.VariantType.NodeId)),
                            ("LastTransition.Number", ua.Variant(0, ua.VariantType.UInt32)),
                            ("LastTransition.TransitionTime", ua.Variant(MIN_DATETIME, ua.VariantType.DateTime))):
            await self.write(self.nid(f"{root}.{path}"), value)
