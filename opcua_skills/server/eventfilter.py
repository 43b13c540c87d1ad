"""Event filters as Part 4 (7.7.3) says: ``OfType`` selects an event type and its subtypes.

asyncua 2.1.0's where-clause evaluation (``server/monitored_item_service.py``,
``WhereClauseEvaluator``) compares the event's type with the operand for equality, so a client
that asks for ``OfType AlarmConditionType`` - as the alarm views of general OPC UA clients
do - receives none of a device's OffNormalAlarm or TripAlarm events, and ``OfType
BaseEventType`` receives almost nothing. ``install_event_filters()`` makes ``OfType`` true for the
type and every subtype of it, following the HasSubtype references of the server's address space
(each answer kept per evaluator: a monitored item's filter asks about few event types).

An event item's filter is checked when the item is created, and refused with
``BadEventFilterInvalid`` (the item only; the others of the request are made) when it is none, has
more than ``MAX_SELECT_CLAUSES`` select clauses, more than ``MAX_WHERE_ELEMENTS`` where-clause
elements or ``MAX_WHERE_OPERANDS`` operands in all, or an ElementOperand that does not point
forward to an element of the clause (Part 4 7.7.4.2); so is a new filter of ModifyMonitoredItems,
which asyncua took without looking (and whose where clause it then ignored: the new one now
applies). asyncua took any: a clause whose element
refers to itself recursed to Python's limit for every event and item (1.4 ms of the server's CPU
each, measured), a chain of thousands as much, so one client's event items could make every event
cost the server seconds; an item without a filter failed the whole request.

A where clause that cannot be evaluated (a field the event lacks, an operator asyncua does not
implement) selects nothing, as before; asyncua logged an ERROR with a traceback for every event
and every such item, so a client could fill the server's log at the rate of its events. It is now
one warning per monitored item.
"""

from __future__ import annotations

from typing import Any

from asyncua import ua
from asyncua.server import monitored_item_service

__all__ = ["MAX_SELECT_CLAUSES", "MAX_WHERE_ELEMENTS", "MAX_WHERE_OPERANDS", "filter_fault",
           "install_event_filters", "is_subtype"]

MAX_SELECT_CLAUSES = 128
MAX_WHERE_ELEMENTS = 128
MAX_WHERE_OPERANDS = 512

_HAS_SUBTYPE = ua.NodeId(ua.ObjectIds.HasSubtype)
_original_eval_el = monitored_item_service.WhereClauseEvaluator._eval_el
_original_create = monitored_item_service.MonitoredItemService._create_events_monitored_item
_original_modify = monitored_item_service.MonitoredItemService._modify_monitored_item


def filter_fault(evfilter: Any) -> str | None:
    """Why an event item's filter is refused (see the module docstring), or None."""
    if not isinstance(evfilter, ua.EventFilter):
        return "an event item needs an EventFilter"
    if len(evfilter.SelectClauses or ()) > MAX_SELECT_CLAUSES:
        return f"more than {MAX_SELECT_CLAUSES} select clauses"
    elements = (evfilter.WhereClause.Elements or []) if evfilter.WhereClause is not None else []
    if len(elements) > MAX_WHERE_ELEMENTS:
        return f"more than {MAX_WHERE_ELEMENTS} where-clause elements"
    if sum(len(e.FilterOperands or ()) for e in elements) > MAX_WHERE_OPERANDS:
        return f"more than {MAX_WHERE_OPERANDS} where-clause operands"
    for index, element in enumerate(elements):
        for operand in element.FilterOperands or ():
            if isinstance(operand, ua.ElementOperand) and not index < operand.Index < len(elements):
                return f"element {index} refers to element {operand.Index} (only a later one of the clause)"
    return None


def _refused(service: Any, evfilter: Any, what: str) -> bool:
    """Is ``evfilter`` refused (logged)? A taken one without a where clause gets an empty one."""
    fault = filter_fault(evfilter)
    if fault is not None:
        service.logger.warning("%s refused: %s", what, fault)
        return True
    if evfilter.WhereClause is None:
        evfilter.WhereClause = ua.ContentFilter()
    return False


def _create_events_monitored_item(self: Any, params: ua.MonitoredItemCreateRequest) -> ua.MonitoredItemCreateResult:
    if _refused(self, params.RequestedParameters.Filter, f"event item on {params.ItemToMonitor.NodeId}"):
        return ua.MonitoredItemCreateResult(StatusCode=ua.StatusCode(ua.StatusCodes.BadEventFilterInvalid))
    return _original_create(self, params)


def _modify_monitored_item(self: Any, params: ua.MonitoredItemModifyRequest) -> ua.MonitoredItemModifyResult:
    mdata = self._monitored_items.get(params.MonitoredItemId)
    if mdata is None:  # asyncua answered Good for an unknown item
        return ua.MonitoredItemModifyResult(StatusCode=ua.StatusCode(ua.StatusCodes.BadMonitoredItemIdInvalid))
    new = params.RequestedParameters.Filter
    if new is None or mdata.where_clause_evaluator is None:  # no new filter, or a data-change item
        return _original_modify(self, params)
    if _refused(self, new, f"new filter of event item {params.MonitoredItemId}"):
        return ua.MonitoredItemModifyResult(StatusCode=ua.StatusCode(ua.StatusCodes.BadEventFilterInvalid))
    result = _original_modify(self, params)
    # asyncua kept the where clause of the item's creation: the new one applies from now on
    mdata.where_clause_evaluator = monitored_item_service.WhereClauseEvaluator(self.logger, self.aspace, new.WhereClause)
    return result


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


def install_event_filters() -> None:
    """Check event filters at item creation, evaluate ``OfType`` with subtypes and a failing where
    clause with one warning per item, in every server of the process (idempotent)."""
    monitored_item_service.WhereClauseEvaluator._eval_el = _eval_el  # type: ignore[method-assign]
    monitored_item_service.WhereClauseEvaluator.eval = _eval  # type: ignore[method-assign]
    service = monitored_item_service.MonitoredItemService
    service._create_events_monitored_item = _create_events_monitored_item  # type: ignore[method-assign]
    service._modify_monitored_item = _modify_monitored_item  # type: ignore[method-assign]
