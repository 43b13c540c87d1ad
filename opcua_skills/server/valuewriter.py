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

__all__ = ["ValueWriter"]

_UNWRITTEN = object()


class ValueWriter:
    """Writes values into one asyncua server's address space (see the module docstring)."""

    def __init__(self, server: Any) -> None:
        self._aspace = server.iserver.aspace
        #: attribute -> node -> [asyncua's AttributeValue, the value last written]
        self._slots: dict[ua.AttributeIds, dict[ua.NodeId, list[Any]]] = {}

    async def write(self, writes: Iterable[tuple[ua.NodeId, ua.Variant]], *, source_timestamp: Any = None,
                    attr: ua.AttributeIds = ua.AttributeIds.Value) -> None:
        """Write each ``(node, value)`` unless its value is the one last written here."""
        slots = self._slots.get(attr)
        if slots is None:
            slots = self._slots[attr] = {}
        for nid, value in writes:
            new = value.Value
            slot = slots.get(nid)
            if slot is None:
                node = self._aspace.get(nid)
                held = None if node is None else node.attributes
                if type(held) is not SlimAttributes:
                    held = None if held is None else held.get(attr)
                slot = slots[nid] = [held, _UNWRITTEN]
            else:
                last = slot[1]
                if last is new or last == new:
                    continue
            slot[1] = new
            held = slot[0]
            dv = ua.DataValue(value, GOOD, source_timestamp)
            if type(held) is SlimAttributes:
                if held.write_plain(attr, dv):
                    continue
                held = held.peek(attr)
            if held is not None and type(held) is not ua.DataValue and _in_place(held, value):
                held.value = dv
            else:
                await self._aspace.write_attribute_value(nid, attr, dv)


def _in_place(attval: Any, value: ua.Variant) -> bool:
    """Whether asyncua's write would only store a new (Good) DataValue of ``value`` in ``attval``."""
    if attval.datachange_callbacks or attval.value_callback is not None or attval.value_setter is not None:
        return False
    old = attval.value
    return old is not None and old.Value is not None and old.Value.VariantType is value.VariantType
