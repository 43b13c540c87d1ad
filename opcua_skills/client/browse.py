"""Discovery of a server's address space by browse names only (DESIGN sections 3.3 and 4).

``browse_devices(conn)`` walks ``Objects`` for objects of our ``DeviceType`` and returns one
:class:`DeviceHandle` per device: its state variables, conditions (expression, predicate),
capabilities with the skills realizing them (``IsRealizedBy`` in the types namespace), skills
(parameters with type, unit, range and value; results; pre/inv/post as (condition, predicate);
Priority and Cost) and device methods. No NodeId is written by hand: every node is found by its
browse name, level by level, with one Browse request per level for the whole server.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from asyncua import ua

from ..statemachine import State
from .connection import Connection

if TYPE_CHECKING:
    from .remote import RemoteCondition, RemoteSkill

__all__ = [
    "CapabilityHandle",
    "ConditionHandle",
    "DeviceHandle",
    "MethodHandle",
    "SkillHandle",
    "ValueInfo",
    "browse_devices",
    "python_type",
]

TYPES_URI = "urn:opcua-skills:types"
HIERARCHICAL = ua.NodeId(ua.ObjectIds.HierarchicalReferences)
_FINAL_CODES = frozenset({int(State.COMPLETED), int(State.STOPPED), int(State.ABORTED)})
SKILL_METHODS = ("Start", "Halt", "Reset", "Suspend", "Resume", "Abort")

_PY_TYPES: dict[str, type] = {
    "Boolean": bool, "Float": float, "Double": float, "String": str,
    **{t: int for t in ("SByte", "Byte", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")},
}  # fmt: skip


def python_type(type_name: str) -> type:
    """The Python type of an OPC UA built-in type name (``object`` if unknown)."""
    return _PY_TYPES.get(type_name, object)


@dataclass
class ValueInfo:
    """A typed variable: a state variable, a skill parameter or a result."""

    name: str
    nodeid: ua.NodeId
    type: str = ""
    unit: str | None = None
    range: tuple[float, float] | None = None
    description: str = ""
    writable: bool = False
    value: Any = None
    connection: Connection | None = field(default=None, repr=False)

    @property
    def current(self) -> Any:
        """The cached (subscribed) value, else the value read while browsing."""
        if self.connection is not None and self.nodeid in self.connection.values:
            return self.connection.values[self.nodeid]
        return self.value

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "type": self.type, "unit": self.unit,
                "range": list(self.range) if self.range else None, "value": _jsonable(self.current),
                "description": self.description}


@dataclass
class ConditionHandle:
    """A condition variable (device-level or mirrored under a skill)."""

    device: str
    name: str
    nodeid: ua.NodeId
    expression: str = ""
    predicate: str = ""
    description: str = ""
    connection: Connection | None = field(default=None, repr=False)

    @property
    def qualified_name(self) -> str:
        return f"{self.device}.{self.name}"

    @property
    def value(self) -> bool | None:
        """The cached value; None when unknown (not subscribed or the connection is lost)."""
        if self.connection is None:
            return None
        v = self.connection.values.get(self.nodeid)
        return None if v is None else bool(v)

    def __call__(self, name: str | None = None) -> RemoteCondition:
        """A RemoteCondition leaf over this condition variable."""
        from .remote import RemoteCondition

        return RemoteCondition(self, name=name)

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "expression": self.expression, "predicate": self.predicate, "value": self.value}


@dataclass
class MethodHandle:
    device: str
    name: str
    object_id: ua.NodeId
    nodeid: ua.NodeId
    inputs: list[str] = field(default_factory=list)


@dataclass
class SkillHandle:
    """A skill on a device: what a RemoteSkill leaf needs, plus what a planner matches on."""

    device: str
    name: str
    root: ua.NodeId
    connection: Connection = field(repr=False)
    description: str = ""
    methods: dict[str, ua.NodeId] = field(default_factory=dict)
    state_cur: ua.NodeId | None = None
    exec_state: ua.NodeId | None = None
    current_state: ua.NodeId | None = None
    result: ua.NodeId | None = None
    failure_reason: ua.NodeId | None = None
    last_refusal: ua.NodeId | None = None
    command_en: ua.NodeId | None = None
    command_op: ua.NodeId | None = None
    parameters: dict[str, ValueInfo] = field(default_factory=dict)
    results: dict[str, ValueInfo] = field(default_factory=dict)
    conditions: dict[str, dict[str, ConditionHandle]] = field(default_factory=dict)
    priority: int = 0
    cost: float = 1.0
    #: STARTING notifications seen; a RemoteSkill compares it before and after its Start call
    start_epoch: int = 0
    #: perf_counter when the cache last saw a final state (Completed/Stopped/Aborted)
    final_seen_at: float | None = None
    _node_class: Any = field(default=None, repr=False)
    _waiters: list[asyncio.Future[None]] = field(default_factory=list, repr=False)

    def state_changed(self, value: Any) -> None:
        """Called by the module for every StateCur notification (and with None on a loss)."""
        if value == State.STARTING:
            self.start_epoch += 1
        elif value in _FINAL_CODES:
            self.final_seen_at = time.perf_counter()
        waiters, self._waiters = self._waiters, []
        for f in waiters:
            if not f.done():
                f.set_result(None)

    async def changed(self, timeout: float | None = None) -> None:
        """Wait for the next state notification (or connection change)."""
        f: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        self._waiters.append(f)
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(f, timeout)

    @property
    def qualified_name(self) -> str:
        return f"{self.device}.{self.name}"

    def _conds(self, kind: str) -> list[tuple[str, str]]:
        return [(c.name, c.predicate) for c in self.conditions.get(kind, {}).values()]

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

    @property
    def state(self) -> State | None:
        """The harmonized state from the subscription cache (None when unknown)."""
        if self.state_cur is None:
            return None
        code = self.connection.values.get(self.state_cur)
        if code is None:
            return None
        try:
            return State(int(code))
        except ValueError:
            return None

    def cached(self, nodeid: ua.NodeId | None, default: Any = None) -> Any:
        if nodeid is None:
            return default
        return self.connection.values.get(nodeid, default)

    def watched_nodes(self) -> list[ua.NodeId]:
        """Nodes a RemoteSkill reads from the cache: state, result, reason, results, conditions."""
        nodes = [self.state_cur, self.exec_state, self.result, self.failure_reason, self.last_refusal, self.command_en]
        nodes += [v.nodeid for v in self.results.values()]
        nodes += [c.nodeid for group in self.conditions.values() for c in group.values()]
        return [n for n in nodes if n is not None]

    @property
    def node_class(self) -> type[RemoteSkill]:
        """A RemoteSkill subclass named ``<Device>.<Skill>`` with one port per parameter/result."""
        if self._node_class is None:
            from .remote import remote_skill_class

            self._node_class = remote_skill_class(self)
        cls: type[RemoteSkill] = self._node_class
        return cls

    def __call__(self, name: str | None = None, **params: Any) -> RemoteSkill:
        """A RemoteSkill leaf: ``skill(Target=0.5)`` or ``skill(Target="{target}")``."""
        return self.node_class(name=name, remap=params)

    def to_json(self) -> dict[str, Any]:
        state = self.state
        return {
            "name": self.name, "description": self.description,
            "state": state.label if state else None,
            "parameters": [p.to_json() for p in self.parameters.values()],
            "results": [r.to_json() for r in self.results.values()],
            **{kind: [c.to_json() for c in self.conditions.get(kind, {}).values()] for kind in ("pre", "inv", "post")},
            "priority": self.priority, "cost": self.cost,
        }  # fmt: skip


@dataclass
class CapabilityHandle:
    device: str
    name: str
    nodeid: ua.NodeId
    description: str = ""
    realized_by: list[str] = field(default_factory=list)


@dataclass
class DeviceHandle:
    """One device on a server, found by browsing."""

    name: str
    nodeid: ua.NodeId
    endpoint: str
    connection: Connection = field(repr=False)
    identification: dict[str, str] = field(default_factory=dict)
    state: dict[str, ValueInfo] = field(default_factory=dict)
    conditions: dict[str, ConditionHandle] = field(default_factory=dict)
    capabilities: dict[str, CapabilityHandle] = field(default_factory=dict)
    skills: dict[str, SkillHandle] = field(default_factory=dict)
    methods: dict[str, MethodHandle] = field(default_factory=dict)
    last_refusal: ua.NodeId | None = None  # why the device last refused a call or write (None: an older server)

    def watched_nodes(self) -> list[ua.NodeId]:
        nodes = [v.nodeid for v in self.state.values()] + [c.nodeid for c in self.conditions.values()]
        for s in self.skills.values():
            nodes += s.watched_nodes()
            nodes += [p.nodeid for p in s.parameters.values()]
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

    def child(self, parent: ua.NodeId, *names: str) -> ua.NodeId | None:
        node: ua.NodeId | None = parent
        for name in names:
            if node is None:
                return None
            ref = self.children.get(node, {}).get(name)
            node = None if ref is None else ref.NodeId
        return node

    def names(self, parent: ua.NodeId | None) -> dict[str, ua.ReferenceDescription]:
        return {} if parent is None else self.children.get(parent, {})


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


async def _expand(conn: Connection, tree: _Tree, nodeids: Iterable[ua.NodeId]) -> None:
    todo = [n for n in dict.fromkeys(nodeids) if n not in tree.children]
    if not todo:
        return
    for nid, refs in zip(todo, await _browse(conn, todo), strict=True):
        tree.children[nid] = {ref.BrowseName.Name: ref for ref in refs}


def _type_name(dt: Any) -> str:
    if isinstance(dt, ua.NodeId) and dt.NamespaceIndex == 0 and isinstance(dt.Identifier, int):
        try:
            return ua.VariantType(dt.Identifier).name
        except ValueError:
            return f"i={dt.Identifier}"
    return str(dt)


async def browse_devices(conn: Connection) -> list[DeviceHandle]:
    """Every device (object of our DeviceType under Objects) on the connected server."""
    ns = conn.namespaces or await conn.read(ua.NodeId(ua.ObjectIds.Server_NamespaceArray))
    if TYPES_URI not in ns:
        return []
    tidx = ns.index(TYPES_URI)
    device_type = ua.NodeId("DeviceType", tidx)
    objects = ua.NodeId(ua.ObjectIds.ObjectsFolder)
    tree = _Tree()
    await _expand(conn, tree, [objects])
    roots = {name: ref.NodeId for name, ref in tree.names(objects).items()
             if ref.TypeDefinition == device_type}
    # level by level, only where our model puts something
    await _expand(conn, tree, roots.values())
    folders = [tree.child(r, f) for r in roots.values()
               for f in ("Identification", "State", "Conditions", "Capabilities", "Skills", "Methods")]
    await _expand(conn, tree, [f for f in folders if f is not None])
    level3: list[ua.NodeId] = []
    for r in roots.values():
        for folder in ("State", "Conditions", "Skills", "Methods"):
            level3 += [ref.NodeId for ref in tree.names(tree.child(r, folder)).values()]
    await _expand(conn, tree, level3)
    level4: list[ua.NodeId] = []
    for r in roots.values():
        for ref in tree.names(tree.child(r, "Skills")).values():
            for sub in ("ParameterSet", "FinalResultData", "Preconditions", "Invariants", "Postconditions",
                        "ExecutionState"):
                n = tree.child(ref.NodeId, sub)
                if n is not None:
                    level4.append(n)
    await _expand(conn, tree, level4)
    level5: list[ua.NodeId] = []
    for r in roots.values():
        for ref in tree.names(tree.child(r, "Skills")).values():
            for sub in ("ParameterSet", "FinalResultData", "Preconditions", "Invariants", "Postconditions"):
                level5 += [c.NodeId for c in tree.names(tree.child(ref.NodeId, sub)).values()]
    await _expand(conn, tree, level5)
    cap_nodes = [ref.NodeId for r in roots.values() for ref in tree.names(tree.child(r, "Capabilities")).values()]
    realized = await _browse(conn, cap_nodes, ua.NodeId("IsRealizedBy", tidx)) if cap_nodes else []
    await _expand(conn, tree, cap_nodes)

    reads: dict[tuple[ua.NodeId, int], Any] = {}
    want: list[tuple[ua.NodeId, int]] = []

    def need(nid: ua.NodeId | None, attr: int = ua.AttributeIds.Value) -> ua.NodeId | None:
        if nid is not None:
            want.append((nid, attr))
        return nid

    devices: list[DeviceHandle] = []
    for dname, root in roots.items():
        dev = DeviceHandle(dname, root, conn.endpoint, conn)
        dev.last_refusal = tree.child(root, "LastRefusal")
        for pname in tree.names(tree.child(root, "Identification")):
            need(tree.child(root, "Identification", pname))
        for vname, ref in tree.names(tree.child(root, "State")).items():
            dev.state[vname] = _value_info(vname, ref.NodeId, tree, need, conn)
        for cname, ref in tree.names(tree.child(root, "Conditions")).items():
            dev.conditions[cname] = _condition(dname, cname, ref.NodeId, tree, need, conn)
        for sname, ref in tree.names(tree.child(root, "Skills")).items():
            dev.skills[sname] = _skill(dname, sname, ref.NodeId, tree, need, conn)
        for mname, ref in tree.names(tree.child(root, "Methods")).items():
            if ref.NodeClass == ua.NodeClass.Method:
                methods = tree.child(root, "Methods")
                assert methods is not None
                dev.methods[mname] = MethodHandle(dname, mname, methods, ref.NodeId)
                need(tree.child(ref.NodeId, "InputArguments"))
        devices.append(dev)
    skill_by_node = {s.root: (d, s) for d in devices for s in d.skills.values()}
    for cnode, refs in zip(cap_nodes, realized, strict=True):
        for d in devices:
            for cname, ref in tree.names(tree.child(d.nodeid, "Capabilities")).items():
                if ref.NodeId == cnode:
                    cap = CapabilityHandle(d.name, cname, cnode)
                    cap.realized_by = [skill_by_node[r.NodeId][1].name for r in refs
                                       if r.NodeId in skill_by_node]
                    d.capabilities[cname] = cap
                    need(tree.child(cnode, "Description"))
    values = await conn.read_many([n for n, a in want if a == ua.AttributeIds.Value]) if want else []
    others = [(n, a) for n, a in want if a != ua.AttributeIds.Value]
    for (n, _a), v in zip([w for w in want if w[1] == ua.AttributeIds.Value], values, strict=True):
        reads[(n, ua.AttributeIds.Value)] = v
    for attr in {a for _n, a in others}:
        nodes = [n for n, a in others if a == attr]
        for n, v in zip(nodes, await conn.read_many(nodes, ua.AttributeIds(attr)), strict=True):
            reads[(n, attr)] = v
    for dev in devices:
        _fill(dev, tree, reads)
    return devices


def _value_info(name: str, nid: ua.NodeId, tree: _Tree, need: Any, conn: Connection) -> ValueInfo:
    info = ValueInfo(name, nid, connection=conn)
    need(nid)
    need(nid, ua.AttributeIds.DataType)
    need(nid, ua.AttributeIds.Description)
    need(tree.child(nid, "EngineeringUnits"))
    need(tree.child(nid, "EURange"))
    return info


def _condition(device: str, name: str, nid: ua.NodeId, tree: _Tree, need: Any, conn: Connection) -> ConditionHandle:
    need(tree.child(nid, "Expression"))
    need(tree.child(nid, "Predicate"))
    need(nid, ua.AttributeIds.Description)
    return ConditionHandle(device, name, nid, connection=conn)


def _skill(device: str, name: str, root: ua.NodeId, tree: _Tree, need: Any, conn: Connection) -> SkillHandle:
    s = SkillHandle(device, name, root, conn)
    for m in SKILL_METHODS:
        n = tree.child(root, m)
        if n is not None:
            s.methods[m] = n
    s.state_cur = tree.child(root, "StateCur")
    s.exec_state = tree.child(root, "ExecutionState", "CurrentState")
    s.current_state = tree.child(root, "CurrentState")
    s.result = tree.child(root, "Result")
    s.failure_reason = tree.child(root, "FailureReason")
    s.last_refusal = tree.child(root, "LastRefusal")
    s.command_en = tree.child(root, "CommandEn")
    s.command_op = tree.child(root, "CommandOp")
    need(tree.child(root, "Priority"))
    need(tree.child(root, "Cost"))
    need(root, ua.AttributeIds.Description)
    for pname, ref in tree.names(tree.child(root, "ParameterSet")).items():
        s.parameters[pname] = _value_info(pname, ref.NodeId, tree, need, conn)
        s.parameters[pname].writable = True
    for rname, ref in tree.names(tree.child(root, "FinalResultData")).items():
        s.results[rname] = _value_info(rname, ref.NodeId, tree, need, conn)
    for kind, folder in (("pre", "Preconditions"), ("inv", "Invariants"), ("post", "Postconditions")):
        s.conditions[kind] = {c: _condition(device, c, ref.NodeId, tree, need, conn)
                              for c, ref in tree.names(tree.child(root, folder)).items()}
    return s


def _fill(dev: DeviceHandle, tree: _Tree, reads: dict[tuple[ua.NodeId, int], Any]) -> None:
    def val(nid: ua.NodeId | None, attr: int = ua.AttributeIds.Value) -> Any:
        return None if nid is None else reads.get((nid, attr))

    def text(v: Any) -> str:
        if isinstance(v, ua.LocalizedText):
            return v.Text or ""
        return "" if v is None else str(v)

    def fill_value(info: ValueInfo) -> None:
        info.value = val(info.nodeid)
        info.type = _type_name(val(info.nodeid, ua.AttributeIds.DataType))
        info.description = text(val(info.nodeid, ua.AttributeIds.Description))
        eu = val(tree.child(info.nodeid, "EngineeringUnits"))
        if isinstance(eu, ua.EUInformation):
            info.unit = text(eu.DisplayName) or None
        rng = val(tree.child(info.nodeid, "EURange"))
        if isinstance(rng, ua.Range):
            info.range = (rng.Low, rng.High)

    def fill_condition(c: ConditionHandle) -> None:
        c.expression = text(val(tree.child(c.nodeid, "Expression")))
        c.predicate = text(val(tree.child(c.nodeid, "Predicate")))
        c.description = text(val(c.nodeid, ua.AttributeIds.Description))

    ident = tree.child(dev.nodeid, "Identification")
    for pname in tree.names(ident):
        dev.identification[pname] = text(val(tree.child(dev.nodeid, "Identification", pname)))
    for info in dev.state.values():
        fill_value(info)
    for c in dev.conditions.values():
        fill_condition(c)
    for cap in dev.capabilities.values():
        cap.description = text(val(tree.child(cap.nodeid, "Description")))
    for s in dev.skills.values():
        prio, cost = val(tree.child(s.root, "Priority")), val(tree.child(s.root, "Cost"))
        s.priority = int(prio) if isinstance(prio, int) else 0
        s.cost = float(cost) if isinstance(cost, int | float) else 1.0
        s.description = text(val(s.root, ua.AttributeIds.Description))
        for info in [*s.parameters.values(), *s.results.values()]:
            fill_value(info)
        for group in s.conditions.values():
            for c in group.values():
                fill_condition(c)
    for m in dev.methods.values():
        args = val(tree.child(m.nodeid, "InputArguments"))
        m.inputs = [a.Name for a in args] if isinstance(args, list) else []
