"""asyncua's per-node store, made smaller: a device's nodes cost little beyond their own data.

asyncua 2.1.0 (``server/address_space.py``) keeps every attribute of every node as an
``AttributeValue``: an object with a ``__dict__`` and its own, almost always empty, dict of
data-change callbacks, holding its own DataValue, Variant and StatusCode - also for the WriteMask
0, the AccessLevel or the DataType that thousands of nodes share. A device of 10 skills is about
480 nodes and 6250 attributes, of which about 230 distinct values: 3 MB per device on a shared
server, most of it these copies.

``slim_node_store()`` makes asyncua build every attribute (of every server in the process, from
then on) as a ``SlimAttributeValue``: slots instead of a ``__dict__``, the callback dict made on
first use, and one DataValue shared by all attributes built with the same constant that nobody
changes in place - a scalar (number, string, bool, NodeId, QualifiedName, LocalizedText) without
timestamps. Sharing is safe because asyncua never changes a stored DataValue: a write replaces the
attribute's DataValue with the written one (``write_attribute_value``), and reads hand it out to
be encoded. Nodes read, write, browse and notify exactly as before.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from asyncua import ua
from asyncua.server import address_space

__all__ = ["SlimAttributeValue", "slim_node_store"]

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

    def __init__(self, value: ua.DataValue) -> None:
        self.value: ua.DataValue | None = shared(value)
        self.value_callback: Callable[[ua.NodeId, ua.AttributeIds], ua.DataValue] | None = None
        self.value_setter: Callable[[Any, ua.AttributeIds, ua.DataValue], None] | None = None
        self._callbacks: dict[int, Callable[..., Any]] | None = None

    @property
    def datachange_callbacks(self) -> dict[int, Callable[..., Any]]:
        if self._callbacks is None:
            self._callbacks = {}
        return self._callbacks

    def __str__(self) -> str:
        return f"AttributeValue({self.value})" if not self.value_callback else f"AttributeValue({self.value_callback})"

    __repr__ = __str__


def slim_node_store() -> None:
    """Build asyncua's attributes as ``SlimAttributeValue`` from now on (idempotent, process-wide)."""
    address_space.AttributeValue = SlimAttributeValue  # type: ignore[misc, assignment]
