"""What a conformance tool checks, over the whole address space of every shipped device and of a
module's published composite skills, from a real client by Browse and Read only:

- every Mandatory child of an instance's type (and its supertypes) is instantiated, with the
  declaration's browse name (namespace included), and every variable has a non-Null value;
- ValueRank and ArrayDimensions agree with the value (scalar or one-dimensional, the length);
- the value's type is the declared DataType, a subtype of it, or the built-in type it is encoded as;
- hierarchical references are there both ways (the child's inverse points at its parent);
- browse names are in namespace 0, DI's, Machinery's, the types namespace or the device's own;
- analog values declare EngineeringUnits and, where the spec has bounds, EURange;
- every method declares InputArguments matching its spec (one-dimensional Argument array).
"""

from __future__ import annotations

from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, Node, ua

from opcua_skills.client import Module
from opcua_skills.client.composite import CompositeSkill
from opcua_skills.model import DeviceSpec, load_device
from opcua_skills.server import DeviceServer
from opcua_skills.server.machinery import DI_URI, MACHINERY_URI

pytestmark = pytest.mark.asyncio(loop_scope="module")

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"
SHIPPED = sorted(p.stem for p in DEVICES.glob("*.yaml") if p.stem != "cell")
HIERARCHICAL = ua.NodeId(ua.ObjectIds.HierarchicalReferences)
MANDATORY = ua.NodeId(ua.ObjectIds.ModellingRule_Mandatory)
STRUCTURES = {ua.ObjectIds.Argument: "Argument", ua.ObjectIds.Range: "Range", ua.ObjectIds.EUInformation: "EUInformation"}


@dataclass
class Walk:
    """What one walk of a device's address space found wrong (empty: conformant)."""

    client: Client
    allowed_ns: set[int]
    problems: list[str] = field(default_factory=list)
    seen: set[ua.NodeId] = field(default_factory=set)
    variables: dict[str, Node] = field(default_factory=dict)  # path -> node
    methods: dict[str, Node] = field(default_factory=dict)
    _mandatory: dict[ua.NodeId, list[ua.QualifiedName]] = field(default_factory=dict)
    _supertypes: dict[ua.NodeId, list[ua.NodeId]] = field(default_factory=dict)

    def bad(self, path: str, what: str) -> None:
        self.problems.append(f"{path}: {what}")

    async def supertypes(self, type_id: ua.NodeId) -> list[ua.NodeId]:
        """``type_id`` and its supertypes, nearest first."""
        if type_id not in self._supertypes:
            chain, current = [type_id], type_id
            while True:
                parents = await self.client.get_node(current).get_referenced_nodes(
                    ua.ObjectIds.HasSubtype, ua.BrowseDirection.Inverse)
                if not parents:
                    break
                current = parents[0].nodeid
                chain.append(current)
            self._supertypes[type_id] = chain
        return self._supertypes[type_id]

    async def mandatory(self, type_id: ua.NodeId) -> list[ua.QualifiedName]:
        """Browse names of the Mandatory children declared by the type and its supertypes."""
        if type_id not in self._mandatory:
            names: list[ua.QualifiedName] = []
            for t in await self.supertypes(type_id):
                for child in await self.client.get_node(t).get_children(refs=ua.ObjectIds.HierarchicalReferences):
                    rules = await child.get_referenced_nodes(ua.ObjectIds.HasModellingRule)
                    if any(r.nodeid == MANDATORY for r in rules):
                        names.append(await child.read_browse_name())
            self._mandatory[type_id] = names
        return self._mandatory[type_id]

    async def node(self, node: Node, path: str) -> None:
        self.seen.add(node.nodeid)
        refs = await node.get_references(refs=ua.ObjectIds.HierarchicalReferences,
                                         direction=ua.BrowseDirection.Forward)
        children = {ref.BrowseName.to_string() for ref in refs}
        type_def = await node.read_type_definition()
        if type_def is not None:
            for name in await self.mandatory(type_def):
                if name.to_string() not in children:
                    self.bad(path, f"mandatory {name.to_string()} of its type is missing")
        for ref in refs:
            child = self.client.get_node(ref.NodeId)
            cpath = f"{path}/{ref.BrowseName.Name}"
            if ref.BrowseName.NamespaceIndex not in self.allowed_ns:
                self.bad(cpath, f"browse name in namespace {ref.BrowseName.NamespaceIndex}")
            back = await child.get_references(refs=ua.ObjectIds.HierarchicalReferences,
                                              direction=ua.BrowseDirection.Inverse)
            if node.nodeid not in {r.NodeId for r in back}:
                self.bad(cpath, "no inverse reference to its parent")
            if ref.NodeId in self.seen:
                continue
            if ref.NodeClass == ua.NodeClass.Variable:
                self.variables[cpath] = child
                await self.variable(child, cpath)
            elif ref.NodeClass == ua.NodeClass.Method:
                self.methods[cpath] = child
            await self.node(child, cpath)

    async def variable(self, node: Node, path: str) -> None:
        dv = await node.read_data_value(raise_on_bad_status=False)
        if dv.Value is None or dv.Value.VariantType == ua.VariantType.Null or dv.Value.Value is None:
            self.bad(path, "value is Null")
            return
        value = dv.Value
        rank = await node.read_value_rank()
        is_array = isinstance(value.Value, list)
        if is_array and rank not in (ua.ValueRank.OneDimension, ua.ValueRank.OneOrMoreDimensions,
                                     ua.ValueRank.Any, ua.ValueRank.ScalarOrOneDimension):
            self.bad(path, f"an array under ValueRank {rank}")
        if not is_array and rank not in (ua.ValueRank.Scalar, ua.ValueRank.Any, ua.ValueRank.ScalarOrOneDimension):
            self.bad(path, f"a scalar under ValueRank {rank}")
        if rank >= 1:
            dims = await node.read_array_dimensions()
            if dims is None or len(dims) != rank:
                self.bad(path, f"ArrayDimensions {dims} for ValueRank {rank}")
            elif is_array and dims[0] not in (0, len(value.Value)):
                self.bad(path, f"ArrayDimensions {dims} for {len(value.Value)} values")
        await self.data_type(node, path, value)

    async def data_type(self, node: Node, path: str, value: ua.Variant) -> None:
        declared = await node.read_data_type()
        if value.VariantType == ua.VariantType.ExtensionObject:
            items = value.Value if isinstance(value.Value, list) else [value.Value]
            name = STRUCTURES.get(declared.Identifier) if declared.NamespaceIndex == 0 else None
            if name is None or not all(type(item).__name__ == name for item in items):  # asyncua has two Arguments
                self.bad(path, f"{type(items[0]).__name__} under DataType {declared.to_string()}")
            return
        actual = ua.NodeId(value.VariantType.value)
        # a subtype of a built-in type (UtcTime, Duration) is encoded as that built-in type
        if declared not in await self.supertypes(actual) and actual not in await self.supertypes(declared):
            self.bad(path, f"a {value.VariantType.name} under DataType {declared.to_string()}")


async def walk(client: Client, device: str) -> Walk:
    types = await client.get_namespace_index("urn:opcua-skills:types")
    own = await client.get_namespace_index(f"urn:opcua-skills:{device}")
    standard = {await client.get_namespace_index(uri) for uri in (DI_URI, MACHINERY_URI)}
    result = Walk(client, {0, types, own, *standard})
    await result.node(await client.nodes.objects.get_child(f"{own}:{device}"), device)
    return result


def spec_values(spec: DeviceSpec) -> dict[str, Any]:
    """Paths of the spec's analog values (relative to the device) -> their specs."""
    values: dict[str, Any] = {f"State/{n}": v for n, v in spec.state.items()}
    for sname, skill in spec.skills.items():
        values.update({f"Skills/{sname}/ParameterSet/{n}": p for n, p in skill.parameters.items()})
        values.update({f"Skills/{sname}/FinalResultData/{n}": r for n, r in skill.results.items()})
    return values


async def check_spec(client: Client, spec: DeviceSpec, found: Walk) -> list[str]:
    """Units, ranges and method arguments the spec declares, as a client reads them."""
    problems = []
    for rel, vspec in spec_values(spec).items():
        path = f"{spec.device}/{rel}"
        if path not in found.variables:
            problems.append(f"{path}: missing")
            continue
        names = {p.split("/")[-1] for p in found.variables if p.startswith(path + "/")}
        if vspec.unit and "EngineeringUnits" not in names:
            problems.append(f"{path}: no EngineeringUnits for unit {vspec.unit}")
        if (getattr(vspec, "min", None) is not None or getattr(vspec, "max", None) is not None) \
                and "EURange" not in names:
            problems.append(f"{path}: no EURange")
    declared = {f"{spec.device}/Methods/{m}": list(ms.inputs) for m, ms in spec.methods.items()}
    declared |= {f"{spec.device}/Skills/{s}/Start": list(sk.parameters) for s, sk in spec.skills.items()}
    for path, inputs in declared.items():
        args_path = f"{path}/InputArguments"
        if not inputs:
            continue
        if args_path not in found.variables:
            problems.append(f"{path}: no InputArguments")
            continue
        args = await found.variables[args_path].read_value()
        if [a.Name for a in args] != inputs:
            problems.append(f"{args_path}: {[a.Name for a in args]} != {inputs}")
    return problems


@pytest_asyncio.fixture(loop_scope="module", scope="module", params=SHIPPED)
async def device(request: pytest.FixtureRequest) -> AsyncIterator[tuple[DeviceServer, Client]]:
    async with DeviceServer(load_device(DEVICES / f"{request.param}.yaml"), journal=None) as server:
        async with Client(server.endpoint) as c:
            yield server, c


async def test_every_shipped_device_address_space_is_conformant(device: tuple[DeviceServer, Client]) -> None:
    server, client = device
    found = await walk(client, server.name)
    assert len(found.variables) > 20 and found.methods
    assert found.problems == []
    assert await check_spec(client, server.spec, found) == []


COMPOSITES = [
    CompositeSkill(
        "Place", lambda module, params: module.skill("Station.Move", Target="{Target}"),
        parameters={"Target": {"type": "Double", "unit": "mm", "min": 0.0, "max": 100.0, "default": 0.0}},
        results={"Reached": {"type": "Double", "unit": "mm"}},
        inv=["Station.NoError"]),
]


async def test_a_modules_composite_skills_are_conformant(station: DeviceServer) -> None:
    async with Module.connect([station.endpoint], name="Cell1") as module:
        published = await module.publish(COMPOSITES)
        async with Client(published.endpoint) as client:
            found = await walk(client, "Cell1")
            assert "Cell1/Skills/Place/ParameterSet/Target/EURange" in found.variables
            assert found.problems == []
            assert await check_spec(client, published.spec, found) == []


async def test_the_walk_reports_a_non_conformant_node(station: DeviceServer) -> None:
    """The checks can fail: a missing mandatory property and a scalar under an array ValueRank
    are reported (the last test of the module: it deletes a node of this module's Station)."""
    async with Client(station.endpoint) as client:
        cond = station.server.get_node(station.nodes.conditions["NoError"])
        await cond.write_value_rank(ua.ValueRank.OneDimension)
        await station.server.get_node(ua.NodeId("Station.Skills.Fail.Deletable", station.idx)).delete()
        try:
            found = await walk(client, "Station")
        finally:
            await cond.write_value_rank(ua.ValueRank.Scalar)
        assert "Station/Skills/Fail: mandatory 0:Deletable of its type is missing" in found.problems
        assert "Station/Conditions/NoError: a scalar under ValueRank 1" in found.problems
