"""Event filters as Part 4 (7.7.3) says: ``OfType`` selects an event type and its subtypes.

asyncua 2.1.0's where-clause evaluation (``server/monitored_item_service.py``,
``WhereClauseEvaluator``) compares the event's type with the operand for equality, so a client
that asks for ``OfType AlarmConditionType`` - as the alarm views of general OPC UA clients
do - receives none of a device's OffNormalAlarm or TripAlarm events, and ``OfType
BaseEventType`` receives almost nothing. ``standard_of_type()`` makes ``OfType`` true for the
type and every subtype of it, following the HasSubtype references of the server's address space
(each answer kept per evaluator: a monitored item's filter asks about few event types).

A where clause that cannot be evaluated (a field the event lacks, an operator asyncua does not
implement) selects nothing, as before; asyncua logged an ERROR with a traceback for every event
and every such item, so a client could fill the server's log at the rate of its events. It is now
one warning per monitored item.
"""

from __future__ import annotations

from typing import Any

from asyncua import ua
from asyncua.server import monitored_item_service

__all__ = ["is_subtype", "standard_of_type"]

_HAS_SUBTYPE = ua.NodeId(ua.ObjectIds.HasSubtype)
_original_eval_el = monitored_item_service.WhereClauseEvaluator._eval_el


def is_subtype(aspace: Any, type_id: ua.NodeId, of: ua.NodeId) -> bool:
    """Is ``type_id`` the type ``of`` or one of its subtypes (inverse HasSubtype in ``aspace``)?"""
    seen: set[ua.NodeId] = set()
    current: ua.NodeId | None = type_id
    while current is not None and current not in seen:
        if current == of:
            return True
        seen.add(current)
        data = aspace.get(current)
        current = next((r.NodeId for r in data.references if r.ReferenceTypeId == _HAS_SUBTYPE and not r.IsForward),
                       None) if data is not None else None
    return False


def _eval_el(self: Any, index: int, event: Any) -> Any:
    element = self.elements[index]
    if element.FilterOperator != ua.FilterOperator.OfType:
        return _original_eval_el(self, index, event)
    of = self._eval_op(element.FilterOperands[0], event)
    known: dict[tuple[Any, Any], bool] = self.__dict__.setdefault("_of_type", {})
    key = (event.EventType, of)
    if key not in known:
        known[key] = isinstance(of, ua.NodeId) and is_subtype(self._aspace, event.EventType, of)
    return known[key]


def _eval(self: Any, event: Any) -> bool:
    if not self.elements:
        return True
    try:
        return bool(self._eval_el(0, event))
    except Exception as exc:  # noqa: BLE001 - any failure selects nothing, as in asyncua
        if not self.__dict__.get("_warned"):
            self._warned = True
            self.logger.warning("an event item's where clause cannot be evaluated (%s: %s): it selects nothing",
                                type(exc).__name__, exc)
        return False


def standard_of_type() -> None:
    """Evaluate ``OfType`` with subtypes, and a failing where clause with one warning per item,
    in every server of the process (idempotent)."""
    monitored_item_service.WhereClauseEvaluator._eval_el = _eval_el  # type: ignore[method-assign]
    monitored_item_service.WhereClauseEvaluator.eval = _eval  # type: ignore[method-assign]
