"""Instances of our types from a recorded template, in one batched AddNodes.

asyncua's ``instantiate`` browses the type for every instance it makes - the type's supertypes,
each child's references and modelling rule, whether the child is already there, every attribute
read one by one - about 350 Browse calls for one skill, most of a device's start-up on a shared
server. ``instantiate(server, parent, type_node, nodeid, bname)`` lets asyncua make the first
instance of a type on a server and records the AddNodes items it sends; every later instance of
that type (with a String NodeId, as all of ours are) is the same items with the instance's own
NodeIds (``<NodeId>.<child>``, as asyncua names them) and BrowseName, added in one AddNodes call.
The nodes, attributes and references are exactly those asyncua makes. The templates belong to
one server and assume its types do not change after the first instance (ours are loaded once,
from the NodeSet, before any device is built).
"""

from __future__ import annotations

import asyncio
import copy
from typing import Any

from asyncua import Node, Server, ua
from asyncua.common import instantiate_util

__all__ = ["instantiate"]

_ATTR = "_opcua_skills_templates"


Templates = dict[ua.NodeId, tuple[ua.NodeId, list[ua.AddNodesItem]]]


def _templates(server: Server) -> tuple[Templates, asyncio.Lock]:
    found: tuple[Templates, asyncio.Lock] | None = getattr(server, _ATTR, None)
    if found is None:
        found = ({}, asyncio.Lock())
        setattr(server, _ATTR, found)
    return found


async def instantiate(server: Server, parent: Node, type_node: Node, nodeid: ua.NodeId,
                      bname: ua.QualifiedName) -> ua.NodeId:
    """An instance of ``type_node`` (mandatory children only) under ``parent``; returns ``nodeid``."""
    templates, recording = _templates(server)
    template = templates.get(type_node.nodeid)
    if template is None or not isinstance(nodeid.Identifier, str):
        async with recording:  # one recording at a time: each wraps the session's add_nodes
            return await _record(parent, type_node, nodeid, bname, templates)
    root, items = template
    prefix, new_prefix = str(root.Identifier), nodeid.Identifier

    def moved(nid: ua.NodeId) -> ua.NodeId:
        ident = nid.Identifier
        if nid.NamespaceIndex == root.NamespaceIndex and isinstance(ident, str) and (
                ident == prefix or ident.startswith(prefix + ".")):
            return ua.NodeId(new_prefix + ident[len(prefix):], nodeid.NamespaceIndex)
        return nid

    batch = []
    for item in items:
        new = copy.copy(item)
        new.NodeAttributes = _attributes(item.NodeAttributes)
        new.RequestedNewNodeId = moved(item.RequestedNewNodeId)
        if item.RequestedNewNodeId == root:
            new.ParentNodeId = parent.nodeid
            new.BrowseName = bname
        else:
            new.ParentNodeId = moved(item.ParentNodeId)
        batch.append(new)
    for result in await server.iserver.isession.add_nodes(batch):
        result.StatusCode.check()
    return nodeid


def _attributes(attrs: Any) -> Any:
    """A copy of an item's NodeAttributes: scalars shared (the address space never changes a
    stored value in place, ``nodestore.py``), lists and array values copied."""
    new = copy.copy(attrs)
    for name in ("ArrayDimensions", "Value"):
        value = getattr(new, name, None)
        if isinstance(value, list) or (isinstance(value, ua.Variant) and isinstance(value.Value, list)):
            setattr(new, name, copy.deepcopy(value))
    return new


async def _record(parent: Node, type_node: Node, nodeid: ua.NodeId, bname: ua.QualifiedName,
                  templates: Templates) -> ua.NodeId:
    """asyncua's instantiate, its AddNodes items kept as the type's template (only the instance's
    own: anything else added meanwhile, by another task, is not part of it)."""
    session: Any = parent.session
    add_nodes = session.add_nodes
    recorded: list[ua.AddNodesItem] = []
    prefix = f"{nodeid.Identifier}."

    def ours(item: ua.AddNodesItem) -> bool:
        nid = item.RequestedNewNodeId
        return nid == nodeid or (nid.NamespaceIndex == nodeid.NamespaceIndex and isinstance(nid.Identifier, str)
                                 and nid.Identifier.startswith(prefix))

    async def recording(items: list[ua.AddNodesItem]) -> list[ua.AddNodesResult]:
        recorded.extend(copy.deepcopy(item) for item in items if ours(item))
        return await add_nodes(items)  # type: ignore[no-any-return]

    installed = vars(session).get("add_nodes")  # a wrapper someone installed on this session, if any
    session.add_nodes = recording
    try:
        await instantiate_util.instantiate(parent, type_node, nodeid=nodeid, bname=bname, instantiate_optional=False)
    finally:
        if installed is None:
            del session.add_nodes
        else:
            session.add_nodes = installed
    if isinstance(nodeid.Identifier, str) and type_node.nodeid not in templates:
        templates[type_node.nodeid] = (nodeid, recorded)
    return nodeid
