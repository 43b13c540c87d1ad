"""Server-side writes of a device's own values, each published once and only when it changed.

A skill transition publishes a dozen variables (docs/wire-contract.md: the harmonized and the
Part 10 state, CommandEn, Result, the methods' Executable, ...), most of which no client watches.
asyncua 2.1.0's ``write_attribute_value`` costs about as much for an unwatched node as the rest
of the transition, so ``ValueWriter`` keeps, per attribute it has written, asyncua's
``AttributeValue`` (on the slim node store, server/nodestore.py, the node's attributes, so that no
``AttributeValue`` is made for a plain one) and the value last written:

- an unchanged value is not written again (no notification, no new SourceTimestamp);
- an attribute with no data-change callback (nobody subscribes to it, it is not historized), no
  value callback or setter, whose value has the new value's VariantType, gets its new
  ``DataValue`` in place - exactly what asyncua's write stores after its checks;
- any other attribute goes through asyncua's ``write_attribute_value``, so monitored items,
  history and its type check see every change as before.

Readers (Read, a new monitored item's first value) find the same ``DataValue`` either way.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from asyncua import ua

from .nodestore import GOOD, SlimAttributes

__all__ = ["ValueSlot", "ValueWriter"]

_UNWRITTEN = object()


class ValueSlot:
    """One attribute of one node as a ``ValueWriter`` keeps it: asyncua's ``AttributeValue`` (or
    the node's slim attributes) and the value last written here."""

    __slots__ = ("nodeid", "attr", "held", "last")

    def __init__(self, nodeid: ua.NodeId, attr: ua.AttributeIds, held: Any) -> None:
        self.nodeid, self.attr, self.held, self.last = nodeid, attr, held, _UNWRITTEN


class ValueWriter:
    """Writes values into one asyncua server's address space (see the module docstring)."""

    def __init__(self, server: Any) -> None:
        self._aspace = server.iserver.aspace
        self._slots: dict[ua.AttributeIds, dict[ua.NodeId, ValueSlot]] = {}

    def slot(self, nid: ua.NodeId, attr: ua.AttributeIds = ua.AttributeIds.Value) -> ValueSlot:
        """The slot of ``nid``'s ``attr``; a caller that writes the same nodes again keeps it."""
        slots = self._slots.get(attr)
        if slots is None:
            slots = self._slots[attr] = {}
        slot = slots.get(nid)
        if slot is None:
            node = self._aspace.get(nid)
            held = None if node is None else node.attributes
            if type(held) is not SlimAttributes:
                held = None if held is None else held.get(attr)
            slot = slots[nid] = ValueSlot(nid, attr, held)
        return slot

    async def write(self, writes: Iterable[tuple[ua.NodeId, ua.Variant]], *, source_timestamp: Any = None,
                    attr: ua.AttributeIds = ua.AttributeIds.Value) -> None:
        """Write each ``(node, value)`` unless its value is the one last written here."""
        await self.write_slots([(self.slot(nid, attr), value) for nid, value in writes], source_timestamp)

    async def write_slots(self, writes: Iterable[tuple[ValueSlot, ua.Variant]], source_timestamp: Any = None) -> None:
        """Write each ``(slot, value)`` unless its value is the one last written here."""
        for slot, value in writes:
            new = value.Value
            last = slot.last
            if last is new or last == new:
                continue
            slot.last = new
            held = slot.held
            dv = ua.DataValue(value, GOOD, source_timestamp)
            if type(held) is SlimAttributes:
                if held.write_plain(slot.attr, dv):
                    continue
                held = held.peek(slot.attr)
            if held is not None and type(held) is not ua.DataValue and _in_place(held, value):
                held.value = dv
            else:
                await self._aspace.write_attribute_value(slot.nodeid, slot.attr, dv)


def _in_place(attval: Any, value: ua.Variant) -> bool:
    """Whether asyncua's write would only store a new (Good) DataValue of ``value`` in ``attval``."""
    if attval.datachange_callbacks or attval.value_callback is not None or attval.value_setter is not None:
        return False
    old = attval.value
    return old is not None and old.Value is not None and old.Value.VariantType is value.VariantType
