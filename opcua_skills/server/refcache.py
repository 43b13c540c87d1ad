"""Reference-subtype cache for asyncua's Browse: the cost of a device's start-up, and of every Browse.

asyncua's ViewService decides whether a reference matches a browse by walking the reference type's
subtype tree from scratch, for every reference of every browsed node: instantiating one skill
browses its type about 300 times and made about 50 000 of those walks, so that a device of 10
skills took seconds to build on a shared server, most of it here. ``cache_reference_subtypes``
keeps each reference type's subtypes once computed and forgets them all whenever a HasSubtype
reference is added (a type loaded at any time) or any node or reference is deleted, so a Browse
answers exactly as before.
"""

from __future__ import annotations

from typing import Any

from asyncua import Server, ua

__all__ = ["cache_reference_subtypes"]

_NULL = ua.NodeId(ua.ObjectIds.Null)
_HAS_SUBTYPE = ua.NodeId(ua.ObjectIds.HasSubtype)


def cache_reference_subtypes(server: Server) -> None:
    """Install the cache on an initialised server's view and node-management services."""
    view = server.iserver.view_service
    nodes = server.iserver.node_mgt_service
    walk = view._get_sub_ref
    subtypes: dict[ua.NodeId, frozenset[ua.NodeId]] = {}

    def suitable_reftype(ref1: ua.NodeId, ref2: ua.NodeId, include_subtypes: bool) -> bool:
        if ref1 == _NULL or ref1 == ref2:
            return True
        if not include_subtypes:
            return False
        known = subtypes.get(ref1)
        if known is None:
            known = subtypes[ref1] = frozenset(walk(ref1))
        return ref2 in known

    add_node, add_reference = nodes._add_node, nodes._add_reference_no_check
    delete_node, delete_reference = nodes._delete_node, nodes._delete_reference

    def added_node(item: ua.AddNodesItem, *args: Any, **kw: Any) -> ua.AddNodesResult:
        if item.ReferenceTypeId == _HAS_SUBTYPE:
            subtypes.clear()
        return add_node(item, *args, **kw)

    def added_reference(sourcedata: Any, addref: ua.AddReferencesItem) -> ua.StatusCode:
        if addref.ReferenceTypeId == _HAS_SUBTYPE:
            subtypes.clear()
        return add_reference(sourcedata, addref)

    def deleted_node(*args: Any, **kw: Any) -> ua.StatusCode:
        subtypes.clear()
        return delete_node(*args, **kw)

    def deleted_reference(*args: Any, **kw: Any) -> ua.StatusCode:
        subtypes.clear()
        return delete_reference(*args, **kw)

    view._suitable_reftype = suitable_reftype
    nodes._add_node = added_node
    nodes._add_reference_no_check = added_reference
    nodes._delete_node = deleted_node
    nodes._delete_reference = deleted_reference
