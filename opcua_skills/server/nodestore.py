"""asyncua's per-node store, made smaller: a device's nodes cost little beyond their own data.

asyncua 2.1.0 (``server/address_space.py``) keeps every attribute of every node as an
``AttributeValue``: an object with a ``__dict__`` and its own, almost always empty, dict of
data-change callbacks, holding its own DataValue, Variant and StatusCode - also for the WriteMask
0, the AccessLevel or the DataType that thousands of nodes share. A device of 10 skills is about
480 nodes and 6250 attributes, of which about 230 distinct values: 3 MB per device on a shared
server, most of it these copies and each node's 13-entry attribute dict.

``slim_node_store()`` makes asyncua build every node (of every server in the process, from then on)
slim:

- a ``SlimNodeData`` in slots, whose ``attributes`` is a ``SlimAttributes``: the attribute ids in a
  ``_Shape`` shared by every node built with the same ones, the values in a tuple;
- each value a plain DataValue until someone asks for its ``AttributeValue`` (a write, a value
  callback or setter, a subscription): only then is a ``SlimAttributeValue`` (slots, its callback
  dict made on first use) made and kept. Reads go through ``peek`` and make nothing;
- one DataValue shared by all attributes built with the same constant that nobody changes in
  place - a scalar (number, string, bool, NodeId, QualifiedName, LocalizedText) without
  timestamps; a node's own NodeId attribute kept as its NodeId (its DataValue made when read);
  one Good StatusCode shared by the DataValues stored.

Sharing is safe because asyncua never changes a stored DataValue or StatusCode: a write replaces
the attribute's DataValue with the written one (``write_attribute_value``), and reads hand it out
to be encoded. Nodes read, write, browse and notify exactly as before.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from typing import Any

from asyncua import ua
from asyncua.server import address_space

__all__ = ["GOOD", "SlimAttributeValue", "SlimAttributes", "SlimNodeData", "slim_node_store"]

_MAX_SHARED = 200_000  # distinct constants kept for sharing; past it, new ones are kept unshared
_shared: dict[tuple[Any, ...], ua.DataValue] = {}


def _key(dv: ua.DataValue) -> tuple[Any, ...] | None:
    """What makes two DataValues interchangeable, or None if ``dv`` must keep its own."""
    if (dv.SourceTimestamp is not None or dv.ServerTimestamp is not None or dv.SourcePicoseconds is not None
            or dv.ServerPicoseconds is not None):
        return None
    variant = dv.Value
    status = dv.StatusCode.value if dv.StatusCode is not None else None
    if variant is None:
        return (status,)
    if variant.is_array or variant.Dimensions is not None:
        return None
    value = variant.Value
    if value is None or isinstance(value, bool | int | float | str | bytes):
        inner: Any = value
    elif isinstance(value, ua.NodeId):
        inner = (value.Identifier, value.NamespaceIndex, value.NodeIdType)
    elif isinstance(value, ua.QualifiedName):
        inner = (value.NamespaceIndex, value.Name)
    elif isinstance(value, ua.LocalizedText):
        inner = (value.Locale, value.Text)
    else:
        return None
    return (status, variant.VariantType, type(value), inner)


def shared(dv: ua.DataValue) -> ua.DataValue:
    """The one DataValue kept for ``dv``'s constant (``dv`` itself the first time), or ``dv``."""
    key = _key(dv)
    if key is None:
        return dv
    known = _shared.get(key)
    if known is not None:
        return known
    if len(_shared) < _MAX_SHARED:
        _shared[key] = dv
    return dv


class SlimAttributeValue:
    """asyncua's ``AttributeValue`` (value, value_callback, value_setter, datachange_callbacks) in slots."""

    __slots__ = ("value", "value_callback", "value_setter", "_callbacks")

    def __init__(self, value: ua.DataValue | None) -> None:
        self.value: ua.DataValue | None = value  # shared (or not) when stored in a node's SlimAttributes
        self.value_callback: Callable[[ua.NodeId, ua.AttributeIds], ua.DataValue] | None = None
        self.value_setter: Callable[[Any, ua.AttributeIds, ua.DataValue], None] | None = None
        self._callbacks: dict[int, Callable[..., Any]] | None = None

    @property
    def datachange_callbacks(self) -> dict[int, Callable[..., Any]]:
        if self._callbacks is None:
            self._callbacks = {}
        return self._callbacks

    def plain(self) -> bool:
        """Whether this is only its value: no callback, setter or data-change callback set."""
        return self.value_callback is None and self.value_setter is None and not self._callbacks

    def __str__(self) -> str:
        return f"AttributeValue({self.value})" if not self.value_callback else f"AttributeValue({self.value_callback})"

    __repr__ = __str__


class _Shape:
    """The attribute ids of the nodes built the same way, in order; shared by all of them."""

    __slots__ = ("keys", "index", "_next")

    def __init__(self, keys: tuple[int, ...]) -> None:
        self.keys = keys
        self.index = {k: i for i, k in enumerate(keys)}
        self._next: dict[int, _Shape] = {}

    def plus(self, key: int) -> _Shape:
        nxt = self._next.get(key)
        if nxt is None:
            nxt = self._next[key] = _Shape((*self.keys, key))
        return nxt


_EMPTY = _Shape(())
GOOD = ua.StatusCode()  # the one Good StatusCode kept (nothing changes a StatusCode in place)


class _OwnNodeId:
    """The NodeId attribute of a node, kept as its NodeId; its DataValue is made when read."""

    __slots__ = ("nodeid",)

    def __init__(self, nodeid: ua.NodeId) -> None:
        self.nodeid = nodeid

    def data_value(self) -> ua.DataValue:
        return ua.DataValue(ua.Variant(self.nodeid, ua.VariantType.NodeId))


def _compact(key: int, dv: ua.DataValue, *, own_nodeid: bool = True) -> Any:
    """What to keep for attribute ``key``'s ``dv``: the node's own NodeId as such, a shared constant, or dv.

    A Good StatusCode is the one shared ``GOOD`` (nothing changes a StatusCode in place)."""
    if (own_nodeid and key == ua.AttributeIds.NodeId and dv.Value is not None
            and isinstance(dv.Value.Value, ua.NodeId) and dv.SourceTimestamp is None and dv.ServerTimestamp is None
            and dv.StatusCode == GOOD):
        return _OwnNodeId(dv.Value.Value)
    if dv.StatusCode is not GOOD and dv.StatusCode == GOOD:
        dv.StatusCode = GOOD
    return shared(dv) if key != ua.AttributeIds.NodeId else dv


class SlimAttributes:
    """A node's ``attributes`` mapping (attribute id -> ``SlimAttributeValue``) in two slots.

    The ids live in a ``_Shape`` shared by every node built with the same attributes; the values in
    a list, each a plain DataValue until someone asks for its ``AttributeValue`` (to write it, set a
    callback or subscribe): that one is then made and kept. Reads (``peek``) make nothing.
    """

    __slots__ = ("_shape", "_values")

    def __init__(self) -> None:
        self._shape = _EMPTY
        self._values: tuple[Any, ...] = ()  # a tuple: no spare capacity; rebuilt when an entry changes

    def peek(self, key: int) -> ua.DataValue | SlimAttributeValue | None:
        """The stored DataValue, or the attribute's ``SlimAttributeValue`` if it has one; None if absent."""
        i = self._shape.index.get(key)
        if i is None:
            return None
        entry = self._values[i]
        return entry.data_value() if type(entry) is _OwnNodeId else entry

    def store(self, key: int, dv: ua.DataValue) -> None:
        """Replace attribute ``key``'s plain DataValue with ``dv`` (it must be plain: see ``peek``)."""
        i = self._shape.index[key]
        self._values = (*self._values[:i], dv, *self._values[i + 1:])

    def write_plain(self, key: int, dv: ua.DataValue) -> bool:
        """Store ``dv`` if attribute ``key`` is a plain DataValue (no AttributeValue made: nobody
        watches it, no callback or setter) of ``dv``'s VariantType - what asyncua's write would do; else False."""
        i = self._shape.index.get(key)
        if i is None:
            return False
        old = self._values[i]
        if (type(old) is not ua.DataValue or old.Value is None or dv.Value is None
                or old.Value.VariantType is not dv.Value.VariantType):
            return False
        self.store(key, dv)
        return True

    def __getitem__(self, key: int) -> Any:
        i = self._shape.index[key]
        entry = self._values[i]
        if type(entry) is ua.DataValue or type(entry) is _OwnNodeId:
            entry = SlimAttributeValue(entry if type(entry) is ua.DataValue else entry.data_value())
            self._values = (*self._values[:i], entry, *self._values[i + 1:])
        return entry

    def get(self, key: int, default: Any = None) -> Any:
        return self[key] if key in self._shape.index else default

    def __setitem__(self, key: int, value: Any) -> None:
        if type(value) is SlimAttributeValue and value.plain() and value.value is not None:
            value = _compact(key, value.value)
        elif type(value) is SlimAttributeValue and value.value is not None:
            value.value = _compact(key, value.value, own_nodeid=False)
        i = self._shape.index.get(key)
        if i is None:
            self._shape = self._shape.plus(key)
            self._values = (*self._values, value)
        else:
            self._values = (*self._values[:i], value, *self._values[i + 1:])

    def __delitem__(self, key: int) -> None:
        i = self._shape.index[key]
        keys, values = self._shape.keys, self._values
        self._shape = _EMPTY
        for k in keys[:i] + keys[i + 1:]:
            self._shape = self._shape.plus(k)
        self._values = values[:i] + values[i + 1:]

    def __contains__(self, key: object) -> bool:
        return key in self._shape.index

    def __iter__(self) -> Iterator[int]:
        return iter(self._shape.keys)

    def __len__(self) -> int:
        return len(self._values)

    def keys(self) -> tuple[int, ...]:
        return self._shape.keys

    def items(self) -> list[tuple[int, Any]]:
        return [(k, self[k]) for k in self._shape.keys]

    def values(self) -> list[Any]:
        return [self[k] for k in self._shape.keys]

    def __str__(self) -> str:
        return str(dict(self.items()))

    __repr__ = __str__


class SlimNodeData:
    """asyncua's ``NodeData`` (nodeid, attributes, references, call) in slots, its attributes slim."""

    __slots__ = ("nodeid", "attributes", "references", "call")

    def __init__(self, nodeid: ua.NodeId) -> None:
        self.nodeid = nodeid
        self.attributes: Any = SlimAttributes()
        self.references: list[ua.ReferenceDescription] = []
        self.call: Callable[..., Any] | None = None

    def __str__(self) -> str:
        return f"NodeData(id:{self.nodeid}, attrs:{self.attributes}, refs:{self.references})"

    __repr__ = __str__


_read_attribute_value = address_space.AddressSpace.read_attribute_value
_write_attribute_value = address_space.AddressSpace.write_attribute_value
_add_unique_reference = address_space.NodeManagementService._add_unique_reference
_NULL_EXPANDED = ua.ExpandedNodeId()
_shared_ids: dict[tuple[Any, ...], ua.NodeId] = {}  # namespace 0 only: a few reference types


def _id_key(nid: ua.NodeId) -> tuple[Any, ...]:
    """What makes two NodeIds interchangeable, their encoding included (``==`` ignores the NodeIdType)."""
    return (type(nid), nid.NodeIdType, nid.NamespaceIndex, nid.Identifier, getattr(nid, "NamespaceUri", None),
            getattr(nid, "ServerIndex", None))


_NULL_EXPANDED_KEY = _id_key(_NULL_EXPANDED)


def _ref_key(desc: ua.ReferenceDescription) -> tuple[Any, ...] | None:
    """What makes two references interchangeable, for those that repeat: inverse ones (every child's
    to its parent), HasTypeDefinition and HasModellingRule; None for the others (a parent's to each child)."""
    ref_type = desc.ReferenceTypeId
    if desc.IsForward and not (ref_type.NamespaceIndex == 0 and ref_type.Identifier in (
            ua.ObjectIds.HasTypeDefinition, ua.ObjectIds.HasModellingRule)):
        return None
    bname, dname = desc.BrowseName, desc.DisplayName
    return (_id_key(ref_type), desc.IsForward, _id_key(desc.NodeId), desc.NodeClass, bname.NamespaceIndex, bname.Name,
            dname.Locale, dname.Text, _id_key(desc.TypeDefinition))


def _shared_id(nodeid: ua.NodeId) -> ua.NodeId:
    key = _id_key(nodeid)
    known = _shared_ids.get(key)
    if known is None:
        known = _shared_ids[key] = nodeid
    return known


def _add_shared_reference(self: Any, nodedata: Any, desc: ua.ReferenceDescription) -> ua.StatusCode:
    """asyncua's ``_add_unique_reference``, keeping one ReferenceDescription per repeated reference of a server.

    Safe to share within one server: asyncua changes a stored reference only to rename its target
    (``_sync_reference_names``), which every reference to that target must follow anyway. Not
    across servers: a rename on one must not show on another."""
    if desc.ReferenceTypeId.NamespaceIndex == 0:
        desc.ReferenceTypeId = _shared_id(desc.ReferenceTypeId)
    if _id_key(desc.TypeDefinition) == _NULL_EXPANDED_KEY:
        desc.TypeDefinition = _NULL_EXPANDED
    key = _ref_key(desc)
    if key is not None:
        shared_refs: dict[tuple[Any, ...], ua.ReferenceDescription] | None = getattr(self, "_slim_refs", None)
        if shared_refs is None:
            shared_refs = self._slim_refs = {}
        known = shared_refs.get(key)
        if known is not None:
            desc = known
        elif len(shared_refs) < _MAX_SHARED:
            shared_refs[key] = desc
    return _add_unique_reference(self, nodedata, desc)  # type: ignore[no-any-return]


def _read_slim(self: Any, nodeid: ua.NodeId, attr: ua.AttributeIds) -> ua.DataValue:
    """asyncua's ``read_attribute_value``, reading a slim node's plain DataValue without making its AttributeValue."""
    node = self._nodes.get(nodeid)
    if node is not None and type(node.attributes) is SlimAttributes:
        entry = node.attributes.peek(attr)
        if type(entry) is ua.DataValue:
            return entry
    return _read_attribute_value(self, nodeid, attr)


async def _write_slim(self: Any, nodeid: ua.NodeId, attr: ua.AttributeIds, value: ua.DataValue) -> ua.StatusCode:
    """asyncua's ``write_attribute_value``; a slim node's plain attribute (no setter, no callbacks to
    call) is written with asyncua's own checks, without making its AttributeValue."""
    node = self._nodes.get(nodeid)
    entry = node.attributes.peek(attr) if node is not None and type(node.attributes) is SlimAttributes else None
    if type(entry) is not ua.DataValue:
        return await _write_attribute_value(self, nodeid, attr, value)  # type: ignore[no-any-return]
    if value.StatusCode is not None and value.StatusCode.is_bad():  # Part 4 7.7.1: the value is set to null
        value = dataclasses.replace(value, Value=ua.Variant(None, ua.VariantType.Null))
    elif not self._is_expected_variant_type(value, SlimAttributeValue(entry), node):
        return ua.StatusCode(ua.StatusCodes.BadTypeMismatch)
    node.attributes.store(attr, value)
    if attr in (ua.AttributeIds.BrowseName, ua.AttributeIds.DisplayName):
        self._sync_reference_names(nodeid, node, attr, value)
    return ua.StatusCode()


def slim_node_store() -> None:
    """Build asyncua's nodes and attributes slim from now on (idempotent, process-wide)."""
    address_space.AttributeValue = SlimAttributeValue  # type: ignore[misc, assignment]
    address_space.NodeData = SlimNodeData  # type: ignore[misc, assignment]
    address_space.AddressSpace.read_attribute_value = _read_slim  # type: ignore[method-assign]
    address_space.AddressSpace.write_attribute_value = _write_slim  # type: ignore[method-assign]
    address_space.NodeManagementService._add_unique_reference = _add_shared_reference  # type: ignore[method-assign]
