"""Discovery of a server's address space by browse names only (docs/wire-contract.md).

``browse_devices(conn)`` walks ``Objects`` for objects of our ``DeviceType`` and decodes each
into the specs a device file gives (``DeviceSpec`` with its ``SkillSpec``, ``ParameterSpec``,
``ConditionSpec``, ... of ``model.py``, through ``codec.py``) plus where each thing is
(``DeviceNodes``, ``SkillNodes``): one :class:`DeviceHandle` per device. A parameter's spec
carries its ``unset`` value and ``required`` flag as the server publishes them; its default is
its ParameterSet value at browse time (what Start uses when the argument is omitted). No NodeId
is written by hand: every node is found by its browse name, level by level, with one Browse
request per level for the whole server. A device that cannot be decoded (a type outside the
contract, a node missing) is left out with a warning naming the reason.

The handles are the discovery record and read-only views of it (``ValueInfo``,
``ConditionHandle``, ...); the live values are the connection's cache, and ``Module.monitor``
decodes their changes.
"""

from __future__ import annotations

import logging
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from asyncua import ua
from pydantic import ValidationError

from ..codec import DeviceNodes, SkillNodes, range_of, type_name, unit_of
from ..contract import (
    CONDITION_FOLDERS,
    REQUIRED_PROPERTY,
    SKILL_METHODS,
    TYPES_URI,
    UNSET_PROPERTY,
    State,
    decode_state,
    skill_key,
)
from ..model import (
    CapabilitySpec,
    ConditionSpec,
    DeviceSpec,
    IdentificationSpec,
    MethodSpec,
    ParameterSpec,
    RangedSpec,
    ResultSpec,
    SkillSpec,
    StateVarSpec,
    ValueSpec,
)
from .connection import Connection

__all__ = [
    "CapabilityHandle",
    "ConditionHandle",
    "DeviceHandle",
    "DeviceNodes",
    "MethodHandle",
    "SkillHandle",
    "ValueInfo",
    "browse_devices",
]

log = logging.getLogger(__name__)

HIERARCHICAL = ua.NodeId(ua.ObjectIds.HierarchicalReferences)
DEVICE_FOLDERS = ("Identification", "State", "Conditions", "Capabilities", "Skills", "Methods")
IDENTIFICATION = {"Manufacturer": "manufacturer", "Model": "model", "SerialNumber": "serial_number",
                  "SoftwareRevision": "software_revision"}


class Undecodable(ValueError):
    """A device on the wire that does not follow the contract."""


# -- what browse returns ------------------------------------------------------------------------


@dataclass(eq=False)
class ValueInfo:
    """A state variable, parameter or result: its spec and node; ``current`` is its live value."""

    name: str
    nodeid: ua.NodeId
    spec: ValueSpec
    connection: Connection | None = field(default=None, repr=False)

    @property
    def type(self) -> str:
        return self.spec.type

    @property
    def unit(self) -> str | None:
        return self.spec.unit

    @property
    def description(self) -> str:
        return self.spec.description

    @property
    def writable(self) -> bool:
        return isinstance(self.spec, ParameterSpec) or bool(getattr(self.spec, "writable", False))

    @property
    def range(self) -> tuple[float, float] | None:
        """(min, max) when the spec has a bound (a missing one is infinite)."""
        spec = self.spec
        if not isinstance(spec, RangedSpec) or (spec.min is None and spec.max is None):
            return None
        return (spec.min if spec.min is not None else float("-inf"), spec.max if spec.max is not None else float("inf"))

    @property
    def current(self) -> Any:
        """The live (subscribed) value, else the value read while browsing."""
        if self.connection is not None and self.nodeid in self.connection.values:
            return self.connection.values[self.nodeid]
        if isinstance(self.spec, StateVarSpec):
            return self.spec.initial
        if isinstance(self.spec, ParameterSpec):
            return self.spec.default
        return None

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "type": self.type, "unit": self.unit,
                "range": list(self.range) if self.range else None, "value": _jsonable(self.current),
                "description": self.description}


@dataclass(eq=False)
class ConditionHandle:
    """A condition variable (device-level or mirrored under a skill)."""

    device: str
    name: str
    nodeid: ua.NodeId
    spec: ConditionSpec
    connection: Connection | None = field(default=None, repr=False)

    @property
    def qualified_name(self) -> str:
        return f"{self.device}.{self.name}"

    @property
    def expression(self) -> str:
        return self.spec.expr

    @property
    def predicate(self) -> str:
        return self.spec.predicate or ""

    @property
    def description(self) -> str:
        return self.spec.description

    @property
    def value(self) -> bool | None:
        """The live value; None when unknown (not subscribed or the connection is lost)."""
        if self.connection is None:
            return None
        v = self.connection.values.get(self.nodeid)
        return None if v is None else bool(v)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "expression": self.expression, "predicate": self.predicate,
                "description": self.description, "value": self.value}


@dataclass(eq=False)
class MethodHandle:
    """A device method (``Methods/<name>``)."""

    device: str
    name: str
    object_id: ua.NodeId
    nodeid: ua.NodeId
    spec: MethodSpec

    @property
    def inputs(self) -> list[str]:
        return list(self.spec.inputs)


@dataclass(eq=False)
class CapabilityHandle:
    device: str
    name: str
    nodeid: ua.NodeId
    spec: CapabilitySpec

    @property
    def description(self) -> str:
        return self.spec.description

    @property
    def realized_by(self) -> list[str]:
        return list(self.spec.realized_by)


@dataclass(eq=False)
class SkillHandle:
    """A skill on a device: its spec, its nodes and its connection (the live view is ``Module.monitor``)."""

    name: str
    spec: SkillSpec
    device_spec: DeviceSpec = field(repr=False)
    nodes: SkillNodes = field(repr=False)
    connection: Connection = field(repr=False)

    @property
    def device(self) -> str:
        return self.device_spec.device

    @property
    def qualified_name(self) -> str:
        return skill_key(self.device, self.name)

    @property
    def description(self) -> str:
        return self.spec.description

    @property
    def priority(self) -> int:
        return self.spec.priority

    @property
    def cost(self) -> float:
        return self.spec.cost

    def _conds(self, kind: str) -> list[tuple[str, str]]:
        return [(c, self.device_spec.predicate(c)) for c in getattr(self.spec, kind)]

    @property
    def pre(self) -> list[tuple[str, str]]:
        """Preconditions as (condition name, predicate)."""
        return self._conds("pre")

    @property
    def inv(self) -> list[tuple[str, str]]:
        return self._conds("inv")

    @property
    def post(self) -> list[tuple[str, str]]:
        return self._conds("post")

    @cached_property
    def parameters(self) -> dict[str, ValueInfo]:
        return {p: ValueInfo(p, self.nodes.parameters[p], s, self.connection) for p, s in self.spec.parameters.items()}

    @cached_property
    def results(self) -> dict[str, ValueInfo]:
        return {r: ValueInfo(r, self.nodes.results[r], s, self.connection) for r, s in self.spec.results.items()}

    @cached_property
    def conditions(self) -> dict[str, dict[str, ConditionHandle]]:
        """kind (pre, inv, post) -> condition name -> the condition's mirror under the skill."""
        return {kind: {c: ConditionHandle(self.device, c, nid, self.device_spec.conditions[c], self.connection)
                       for c, nid in self.nodes.conditions.get(kind, {}).items()} for kind in CONDITION_FOLDERS}

    @property
    def state(self) -> State | None:
        """The harmonized state from the subscription cache (None when unknown)."""
        return decode_state(self.connection.values.get(self.nodes.state_cur))

    def watched_nodes(self) -> list[ua.NodeId]:
        """What a RemoteSkill reads: state, result, reason, refusal, commands, results, conditions, parameters."""
        n = self.nodes
        nodes = [n.state_cur, n.exec_state, n.result, n.failure_reason, n.last_refusal, n.command_en]
        nodes += [*n.results.values(), *n.parameters.values()]
        return nodes + [nid for group in n.conditions.values() for nid in group.values()]

    def to_json(self) -> dict[str, Any]:
        state = self.state
        return {
            "name": self.name, "description": self.description,
            "state": state.label if state else None,
            "parameters": [p.to_json() for p in self.parameters.values()],
            "results": [r.to_json() for r in self.results.values()],
            **{kind: [c.to_json() for c in self.conditions[kind].values()] for kind in CONDITION_FOLDERS},
            "priority": self.priority, "cost": self.cost,
        }  # fmt: skip


@dataclass(eq=False)
class DeviceHandle:
    """One device on a server: its spec (as decoded), its nodes, its skills."""

    spec: DeviceSpec
    nodes: DeviceNodes = field(repr=False)
    endpoint: str
    connection: Connection = field(repr=False)

    @property
    def name(self) -> str:
        return self.spec.device

    @property
    def nodeid(self) -> ua.NodeId:
        return self.nodes.root

    @property
    def last_refusal(self) -> ua.NodeId | None:
        return self.nodes.last_refusal

    @property
    def identification(self) -> dict[str, str]:
        ident = self.spec.identification
        return {wire: getattr(ident, attr) for wire, attr in IDENTIFICATION.items()}

    @cached_property
    def state(self) -> dict[str, ValueInfo]:
        return {v: ValueInfo(v, self.nodes.state[v], s, self.connection) for v, s in self.spec.state.items()}

    @cached_property
    def conditions(self) -> dict[str, ConditionHandle]:
        return {c: ConditionHandle(self.name, c, self.nodes.conditions[c], s, self.connection)
                for c, s in self.spec.conditions.items()}

    @cached_property
    def capabilities(self) -> dict[str, CapabilityHandle]:
        return {c: CapabilityHandle(self.name, c, self.nodes.capabilities[c], s)
                for c, s in self.spec.capabilities.items()}

    @cached_property
    def skills(self) -> dict[str, SkillHandle]:
        return {s: SkillHandle(s, spec, self.spec, self.nodes.skills[s], self.connection)
                for s, spec in self.spec.skills.items()}

    @cached_property
    def methods(self) -> dict[str, MethodHandle]:
        folder = self.nodes.methods_folder
        assert folder is not None or not self.spec.methods
        return {m: MethodHandle(self.name, m, folder, self.nodes.methods[m], s)  # type: ignore[arg-type]
                for m, s in self.spec.methods.items()}

    def watched_nodes(self) -> list[ua.NodeId]:
        nodes = [*self.nodes.state.values(), *self.nodes.conditions.values()]
        for s in self.skills.values():
            nodes += s.watched_nodes()
        return nodes

    async def call(self, method: str, *args: Any) -> list[Any]:
        """Call a device method (``Methods/<name>``) with plain Python or Variant arguments."""
        m = self.methods[method]
        return await self.connection.call(m.object_id, m.nodeid, *args)

    def to_json(self) -> dict[str, Any]:
        return {
            "device": self.name, "endpoint": self.endpoint, "identification": self.identification,
            "state": [v.to_json() for v in self.state.values()],
            "conditions": [c.to_json() for c in self.conditions.values()],
            "capabilities": [{"name": c.name, "description": c.description, "realized_by": c.realized_by}
                             for c in self.capabilities.values()],
            "skills": [s.to_json() for s in self.skills.values()],
            "methods": [{"name": m.name, "inputs": m.inputs} for m in self.methods.values()],
        }  # fmt: skip


def _jsonable(v: Any) -> Any:
    if v is None or isinstance(v, bool | int | float | str):
        return v
    if isinstance(v, list):
        return [_jsonable(x) for x in v]
    return str(v)


# -- browsing -------------------------------------------------------------------------------


class _Tree:
    """Browse results: nodeid -> {browse name: ReferenceDescription}."""

    def __init__(self) -> None:
        self.children: dict[ua.NodeId, dict[str, ua.ReferenceDescription]] = {}

    def child(self, parent: ua.NodeId | None, *names: str) -> ua.NodeId | None:
        node = parent
        for name in names:
            if node is None:
                return None
            ref = self.children.get(node, {}).get(name)
            node = None if ref is None else ref.NodeId
        return node

    def names(self, parent: ua.NodeId | None) -> dict[str, ua.ReferenceDescription]:
        return {} if parent is None else self.children.get(parent, {})

    def kids(self, parents: Iterable[ua.NodeId | None]) -> list[ua.NodeId]:
        return [ref.NodeId for p in parents for ref in self.names(p).values()]


async def _browse(conn: Connection, nodeids: Sequence[ua.NodeId], reftype: ua.NodeId = HIERARCHICAL,
                  ) -> list[list[ua.ReferenceDescription]]:
    client = conn._client()
    out: list[list[ua.ReferenceDescription]] = []
    for i in range(0, len(nodeids), 200):
        params = ua.BrowseParameters()
        params.View = ua.ViewDescription()
        params.RequestedMaxReferencesPerNode = 0
        for nid in nodeids[i:i + 200]:
            d = ua.BrowseDescription()
            d.NodeId = conn.to_server(nid)
            d.BrowseDirection = ua.BrowseDirection.Forward
            d.ReferenceTypeId = conn.to_server(reftype)
            d.IncludeSubtypes = True
            d.NodeClassMask = 0
            d.ResultMask = ua.BrowseResultMask.All
            params.NodesToBrowse.append(d)
        results = await client.uaclient.browse(params)
        for r in results:
            refs = list(r.References or [])
            for ref in refs:
                ref.NodeId = conn.from_server(ref.NodeId)
                ref.TypeDefinition = conn.from_server(ref.TypeDefinition)
            out.append(refs)
    return out


async def _expand(conn: Connection, tree: _Tree, nodeids: Iterable[ua.NodeId | None]) -> None:
    todo = [n for n in dict.fromkeys(nodeids) if n is not None and n not in tree.children]
    if not todo:
        return
    for nid, refs in zip(todo, await _browse(conn, todo), strict=True):
        tree.children[nid] = {ref.BrowseName.Name: ref for ref in refs}


_SKILL_FOLDERS = ("ParameterSet", "FinalResultData", *CONDITION_FOLDERS.values())
_VALUE_ATTRIBUTES = (ua.AttributeIds.Value, ua.AttributeIds.DataType, ua.AttributeIds.Description,
                     ua.AttributeIds.ArrayDimensions, ua.AttributeIds.AccessLevel)


_DEVICES_PER_PASS = 20  # devices browsed and decoded together: bounds the browse results held at once


async def browse_devices(conn: Connection) -> list[DeviceHandle]:
    """Every device (object of our DeviceType under Objects) on the connected server.

    Devices are walked ``_DEVICES_PER_PASS`` at a time (each level of them in as few requests as the
    chunk sizes allow), so the raw browse results of a hundred devices are never all held at once."""
    ns = conn.namespaces or await conn.read(ua.NodeId(ua.ObjectIds.Server_NamespaceArray))
    if TYPES_URI not in ns:
        return []
    tidx = ns.index(TYPES_URI)
    device_type = ua.NodeId("DeviceType", tidx)
    objects = ua.NodeId(ua.ObjectIds.ObjectsFolder)
    top = _Tree()
    await _expand(conn, top, [objects])
    found = [(name, ref.NodeId) for name, ref in top.names(objects).items() if ref.TypeDefinition == device_type]
    devices = []
    for i in range(0, len(found), _DEVICES_PER_PASS):
        devices += await _browse_pass(conn, dict(found[i:i + _DEVICES_PER_PASS]), tidx)
    return devices


async def _browse_pass(conn: Connection, roots: dict[str, ua.NodeId], tidx: int) -> list[DeviceHandle]:
    """The devices at ``roots`` (name -> node), level by level, only where our model puts something."""
    tree = _Tree()
    await _expand(conn, tree, roots.values())
    await _expand(conn, tree, [tree.child(r, f) for r in roots.values() for f in DEVICE_FOLDERS])
    await _expand(conn, tree, tree.kids(tree.child(r, f) for r in roots.values()
                                        for f in ("State", "Conditions", "Skills", "Methods")))
    skills = tree.kids(tree.child(r, "Skills") for r in roots.values())
    await _expand(conn, tree, [tree.child(s, sub) for s in skills
                               for sub in (*_SKILL_FOLDERS, "ExecutionState", "CurrentState", "LastTransition")])
    await _expand(conn, tree, [*tree.kids(tree.child(s, f) for s in skills for f in _SKILL_FOLDERS),
                               *(tree.child(s, "ExecutionState", "CurrentState") for s in skills)])
    cap_nodes = tree.kids(tree.child(r, "Capabilities") for r in roots.values())
    realized = await _browse(conn, cap_nodes, ua.NodeId("IsRealizedBy", tidx)) if cap_nodes else []
    await _expand(conn, tree, cap_nodes)
    realized_by = dict(zip(cap_nodes, realized, strict=True))

    reader = _Reader()
    decoders = {name: _DeviceDecoder(name, root, tree, reader, realized_by) for name, root in roots.items()}
    await reader.read(conn)
    devices = []
    for name, decoder in decoders.items():
        try:
            spec, nodes = decoder.decode()
        except (Undecodable, ValidationError) as exc:
            log.warning("%s: device %s left out: %s", conn.endpoint, name, _reason(exc))
            continue
        devices.append(DeviceHandle(spec, nodes, conn.endpoint, conn))
    return devices


def _reason(exc: Exception) -> str:
    if isinstance(exc, ValidationError):
        err = exc.errors()[0]
        return f"{'.'.join(map(str, err['loc']))}: {err['msg']}"
    return str(exc)


class _Reader:
    """Attribute reads collected while walking the tree, made in one request per attribute."""

    def __init__(self) -> None:
        self.wanted: dict[int, list[ua.NodeId]] = {}
        self.values: dict[tuple[ua.NodeId, int], Any] = {}

    def need(self, nid: ua.NodeId | None, *attributes: int) -> None:
        if nid is not None:
            for attr in attributes or (ua.AttributeIds.Value,):
                self.wanted.setdefault(attr, []).append(nid)

    async def read(self, conn: Connection) -> None:
        for attr, nodes in self.wanted.items():
            nodes = list(dict.fromkeys(nodes))
            for nid, value in zip(nodes, await conn.read_many(nodes, ua.AttributeIds(attr)), strict=True):
                self.values[(nid, attr)] = value

    def get(self, nid: ua.NodeId | None, attr: int = ua.AttributeIds.Value) -> Any:
        return None if nid is None else self.values.get((nid, attr))

    def text(self, nid: ua.NodeId | None, attr: int = ua.AttributeIds.Value) -> str:
        v = self.get(nid, attr)
        if isinstance(v, ua.LocalizedText):
            return v.Text or ""
        return "" if v is None else str(v)


class _DeviceDecoder:
    """One device: asks for the attributes it needs while walking, decodes them after the read."""

    def __init__(self, name: str, root: ua.NodeId, tree: _Tree, reader: _Reader,
                 realized_by: Mapping[ua.NodeId, list[ua.ReferenceDescription]]) -> None:
        self.name, self.root, self.tree, self.reader, self.realized_by = name, root, tree, reader, realized_by
        need = reader.need
        for folder in ("Identification", "State", "Conditions", "Capabilities", "Methods"):
            for nid in self.members(self.root, folder).values():
                need(nid)
                if folder == "State":
                    self.need_value(nid)
                elif folder == "Conditions":
                    self.need_condition(nid)
                elif folder == "Capabilities":
                    need(tree.child(nid, "Description"))
                elif folder == "Methods":
                    need(tree.child(nid, "InputArguments"))
        for nid in self.members(self.root, "Skills").values():
            need(tree.child(nid, "Priority"))
            need(tree.child(nid, "Cost"))
            need(nid, ua.AttributeIds.Description)
            for folder in ("ParameterSet", "FinalResultData"):
                for value in self.members(nid, folder).values():
                    self.need_value(value)
                    need(tree.child(value, REQUIRED_PROPERTY))
                    need(tree.child(value, UNSET_PROPERTY))
            for folder in CONDITION_FOLDERS.values():
                for cond in self.members(nid, folder).values():
                    self.need_condition(cond)

    def members(self, parent: ua.NodeId | None, folder: str) -> dict[str, ua.NodeId]:
        return {n: ref.NodeId for n, ref in self.tree.names(self.tree.child(parent, folder)).items()}

    def need_value(self, nid: ua.NodeId) -> None:
        self.reader.need(nid, *_VALUE_ATTRIBUTES)
        self.reader.need(self.tree.child(nid, "EngineeringUnits"))
        self.reader.need(self.tree.child(nid, "EURange"))

    def need_condition(self, nid: ua.NodeId) -> None:
        self.reader.need(self.tree.child(nid, "Expression"))
        self.reader.need(self.tree.child(nid, "Predicate"))
        self.reader.need(nid, ua.AttributeIds.Description)

    # -- decoding -------------------------------------------------------------------------------

    def value_fields(self, nid: ua.NodeId, what: str) -> dict[str, Any]:
        r = self.reader
        tname = type_name(r.get(nid, ua.AttributeIds.DataType))
        if tname is None:
            raise Undecodable(f"{what} has the DataType {r.get(nid, ua.AttributeIds.DataType)}, not one of the contract")
        dims = r.get(nid, ua.AttributeIds.ArrayDimensions)
        fields: dict[str, Any] = {"type": tname, "unit": unit_of(r.get(self.tree.child(nid, "EngineeringUnits")))}
        fields["description"] = _own(r.text(nid, ua.AttributeIds.Description), what.rpartition(".")[2])
        if isinstance(dims, list) and len(dims) == 1 and dims[0]:
            fields["length"] = dims[0]
        return fields

    def ranged(self, nid: ua.NodeId, what: str) -> dict[str, Any]:
        fields = self.value_fields(nid, what)
        lo, hi = range_of(self.reader.get(self.tree.child(nid, "EURange")))
        return {**fields, **({"min": lo} if lo is not None else {}), **({"max": hi} if hi is not None else {})}

    def state_var(self, nid: ua.NodeId, what: str) -> StateVarSpec:
        fields = self.ranged(nid, what)
        access = self.reader.get(nid, ua.AttributeIds.AccessLevel)
        fields["writable"] = isinstance(access, int) and bool(access & ua.AccessLevel.CurrentWrite.mask)
        return _with_value(StateVarSpec, fields, "initial", self.reader.get(nid))

    def parameter(self, nid: ua.NodeId, what: str) -> ParameterSpec:
        fields = self.ranged(nid, what)
        required = self.reader.get(self.tree.child(nid, REQUIRED_PROPERTY))
        unset = self.reader.get(self.tree.child(nid, UNSET_PROPERTY))
        if required is True:
            return ParameterSpec(**fields, required=True, unset=unset)
        return _with_value(ParameterSpec, {**fields, "unset": unset}, "default", self.reader.get(nid))

    def condition(self, nid: ua.NodeId, name: str) -> ConditionSpec:
        r = self.reader
        predicate = r.text(self.tree.child(nid, "Predicate")) or None
        return ConditionSpec(expr=r.text(self.tree.child(nid, "Expression")), predicate=predicate,
                             description=_own(r.text(nid, ua.AttributeIds.Description), name))

    def skill(self, sname: str, root: ua.NodeId) -> tuple[SkillSpec, SkillNodes]:
        tree, r = self.tree, self.reader
        what = f"{self.name}.{sname}"
        nodes = _skill_nodes(tree, root, what)
        params, results = {}, {}
        for pname, nid in self.members(root, "ParameterSet").items():
            params[pname] = self.parameter(nid, f"{what}.{pname}")
            nodes.parameters[pname] = nid
        for rname, nid in self.members(root, "FinalResultData").items():
            results[rname] = ResultSpec(**self.value_fields(nid, f"{what}.{rname}"))
            nodes.results[rname] = nid
        for kind, folder in CONDITION_FOLDERS.items():
            nodes.conditions[kind] = self.members(root, folder)
        prio, cost = r.get(tree.child(root, "Priority")), r.get(tree.child(root, "Cost"))
        spec = SkillSpec(description=_own(r.text(root, ua.AttributeIds.Description), sname),
                         parameters=params, results=results, pre=list(nodes.conditions["pre"]),
                         inv=list(nodes.conditions["inv"]), post=list(nodes.conditions["post"]),
                         priority=prio if isinstance(prio, int) else 0,
                         cost=float(cost) if isinstance(cost, int | float) else 1.0)
        return spec, nodes

    def decode(self) -> tuple[DeviceSpec, DeviceNodes]:
        tree, r = self.tree, self.reader
        nodes = DeviceNodes(self.root, tree.child(self.root, "LastRefusal"), tree.child(self.root, "Methods"))
        ident = IdentificationSpec(**{attr: r.text(tree.child(self.root, "Identification", wire))
                                      for wire, attr in IDENTIFICATION.items()})
        state = {}
        for vname, nid in self.members(self.root, "State").items():
            state[vname] = self.state_var(nid, f"{self.name}.{vname}")
            nodes.state[vname] = nid
        conditions = {}
        for cname, nid in self.members(self.root, "Conditions").items():
            conditions[cname] = self.condition(nid, cname)
            nodes.conditions[cname] = nid
        skills = {}
        for sname, nid in self.members(self.root, "Skills").items():
            skills[sname], nodes.skills[sname] = self.skill(sname, nid)
        for sname, sspec in skills.items():
            unknown = [c for kind in CONDITION_FOLDERS for c in getattr(sspec, kind) if c not in conditions]
            if unknown:
                raise Undecodable(f"skill {sname} mirrors {', '.join(unknown)}, which the device does not publish")
        skill_of = {n.root: s for s, n in nodes.skills.items()}
        capabilities = {}
        for capname, nid in self.members(self.root, "Capabilities").items():
            capabilities[capname] = CapabilitySpec(
                realized_by=[skill_of[ref.NodeId] for ref in self.realized_by.get(nid, []) if ref.NodeId in skill_of],
                description=r.text(tree.child(nid, "Description")))
            nodes.capabilities[capname] = nid
        methods = {}
        for mname, ref in tree.names(nodes.methods_folder).items():
            if ref.NodeClass == ua.NodeClass.Method:
                methods[mname] = self.method(ref.NodeId, f"{self.name}.{mname}")
                nodes.methods[mname] = ref.NodeId
        spec = DeviceSpec(device=self.name, identification=ident, state=state, conditions=conditions,
                          capabilities=capabilities, skills=skills, methods=methods)
        return spec, nodes

    def method(self, nid: ua.NodeId, what: str) -> MethodSpec:
        args = self.reader.get(self.tree.child(nid, "InputArguments"))
        inputs = {}
        for arg in args if isinstance(args, list) else []:
            tname = type_name(arg.DataType)
            if tname is None:
                raise Undecodable(f"{what}: input {arg.Name} has the DataType {arg.DataType}, not one of the contract")
            length = arg.ArrayDimensions[0] if arg.ValueRank == 1 and arg.ArrayDimensions else None
            inputs[arg.Name] = RangedSpec(type=tname, length=length)  # type: ignore[arg-type]
        return MethodSpec(inputs=inputs)


def _own(description: str, name: str) -> str:
    """A Description attribute, "" when it only repeats the browse name (asyncua's default)."""
    return "" if description == name else description


def _with_value(cls: type[Any], fields: dict[str, Any], key: str, value: Any) -> Any:
    """``cls(**fields, key=value)``, or without the value when the spec refuses it."""
    if value is not None:
        try:
            return cls(**fields, **{key: value})
        except ValidationError:
            pass
    return cls(**fields)


def _skill_nodes(tree: _Tree, root: ua.NodeId, what: str) -> SkillNodes:
    def need(*path: str) -> ua.NodeId:
        nid = tree.child(root, *path)
        if nid is None:
            raise Undecodable(f"skill {what} has no {'/'.join(path)}")
        return nid

    return SkillNodes(
        root=root,
        current_state=need("CurrentState"), current_state_id=need("CurrentState", "Id"),
        current_state_number=need("CurrentState", "Number"),
        last_transition=need("LastTransition"), last_transition_id=need("LastTransition", "Id"),
        last_transition_number=need("LastTransition", "Number"),
        last_transition_time=need("LastTransition", "TransitionTime"),
        exec_state=need("ExecutionState", "CurrentState"), exec_state_id=need("ExecutionState", "CurrentState", "Id"),
        exec_state_number=need("ExecutionState", "CurrentState", "Number"),
        state_cur=need("StateCur"), command_en=need("CommandEn"), command_op=need("CommandOp"),
        result=need("Result"), failure_reason=need("FailureReason"), last_refusal=need("LastRefusal"),
        methods={m: need(m) for m in SKILL_METHODS},
    )  # fmt: skip

