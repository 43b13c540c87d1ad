"""Event filters on our servers: ``OfType`` selects the type and its subtypes (Part 4 7.7.3).

asyncua 2.1.0 compared the event's type for equality, so an alarm view's ``OfType
AlarmConditionType`` saw none of the devices' alarms (the node-opcua side is in
``tests/interop/conventions.mjs``). A real ServerHost and asyncua client on 127.0.0.1.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, ua

from opcua_skills.client.alarms import ALARM_FILTER
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer, ServerHost
from opcua_skills.server.eventfilter import MAX_SELECT_CLAUSES, MAX_WHERE_ELEMENTS
from opcua_skills.server.limits import DEFAULT_LIMITS

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]

I = ua.ObjectIds  # noqa: E741


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def host() -> AsyncIterator[ServerHost]:
    host = ServerHost("Filters")
    await host.start()
    try:
        yield host
    finally:
        await host.stop()


class Collect:
    def __init__(self) -> None:
        self.events: list[Any] = []

    def event_notification(self, event: Any) -> None:
        self.events.append(event)


def of_type(type_id: int) -> ua.EventFilter:
    evfilter = ua.EventFilter()
    select = ua.SimpleAttributeOperand(TypeDefinitionId=ua.NodeId(I.BaseEventType),
                                       BrowsePath=[ua.QualifiedName("EventType", 0)], AttributeId=ua.AttributeIds.Value)
    evfilter.SelectClauses = [select]
    evfilter.WhereClause = ua.ContentFilter(Elements=[ua.ContentFilterElement(
        FilterOperator=ua.FilterOperator.OfType, FilterOperands=[ua.LiteralOperand(Value=ua.Variant(ua.NodeId(type_id)))])])
    return evfilter


async def received(host: ServerHost, filters: dict[str, ua.EventFilter], fire: Any) -> dict[str, list[Any]]:
    """The events each filter's item on the Server object received while ``fire()`` ran."""
    async with Client(host.endpoint, timeout=5) as client:
        collected = {name: Collect() for name in filters}
        for name, evfilter in filters.items():
            sub = await client.create_subscription(0, collected[name])
            await sub.subscribe_events(client.nodes.server, evfilter=evfilter)
        await fire()
        await asyncio.sleep(0.3)
        return {name: c.events for name, c in collected.items()}


async def test_of_type_selects_the_type_and_its_subtypes_only(host: ServerHost) -> None:
    """A vendor's subtype of OffNormalAlarmType reaches OfType AlarmConditionType and the module's
    alarm filter (which lists the standard types, so it needs OfType for this one)."""
    server = host.server
    vendor = await server.create_custom_event_type(2, "VendorAlarmType", ua.NodeId(I.OffNormalAlarmType))
    generator = await server.get_event_generator(vendor, server.nodes.server)

    async def fire() -> None:
        await generator.trigger(message="a vendor's alarm")

    got = await received(host, {"alarms": of_type(I.AlarmConditionType), "all": of_type(I.BaseEventType),
                                "trip": of_type(I.TripAlarmType), "module": ALARM_FILTER}, fire)
    assert [len(got[k]) for k in ("alarms", "all", "module")] == [1, 1, 1]
    assert got["alarms"][0].EventType == vendor.nodeid
    assert got["trip"] == []  # a sibling type: an OffNormalAlarm is no TripAlarm


async def test_a_where_clause_that_fails_logs_once_not_for_every_event(host: ServerHost,
                                                                       caplog: pytest.LogCaptureFixture) -> None:
    """asyncua logged an ERROR with a traceback per event and item: a log flood at the events' rate."""
    server = host.server
    generator = await server.get_event_generator(ua.NodeId(I.BaseEventType), server.nodes.server)
    bad = of_type(I.BaseEventType)
    message = ua.SimpleAttributeOperand(TypeDefinitionId=ua.NodeId(I.BaseEventType),
                                        BrowsePath=[ua.QualifiedName("Message", 0)], AttributeId=ua.AttributeIds.Value)
    bad.WhereClause = ua.ContentFilter(Elements=[ua.ContentFilterElement(  # asyncua does not implement Like
        FilterOperator=ua.FilterOperator.Like, FilterOperands=[message, ua.LiteralOperand(Value=ua.Variant("event%"))])])

    async def fire() -> None:
        for n in range(50):
            await generator.trigger(message=f"event {n}")

    with caplog.at_level("WARNING", logger="asyncua.server"):
        got = await received(host, {"bad": bad, "all": of_type(I.BaseEventType)}, fire)
    assert got["bad"] == [] and len(got["all"]) == 50
    failures = [r for r in caplog.records if r.name.startswith("asyncua.server.monitored_item_service")]
    assert len(failures) == 1, [r.getMessage() for r in failures]


def item(evfilter: object, handle: int = 7) -> ua.MonitoredItemCreateRequest:
    request = ua.MonitoredItemCreateRequest()
    request.ItemToMonitor = ua.ReadValueId(NodeId=ua.NodeId(I.Server), AttributeId=ua.AttributeIds.EventNotifier)
    request.MonitoringMode = ua.MonitoringMode.Reporting
    request.RequestedParameters = ua.MonitoringParameters(ClientHandle=handle, QueueSize=10, Filter=evfilter)
    return request


def referring(*targets: int) -> ua.EventFilter:
    """A where clause of Not elements, element i referring to element ``targets[i]``."""
    evfilter = of_type(I.BaseEventType)
    evfilter.WhereClause = ua.ContentFilter(Elements=[ua.ContentFilterElement(
        FilterOperator=ua.FilterOperator.Not, FilterOperands=[ua.ElementOperand(Index=t)]) for t in targets]
        + [ua.ContentFilterElement(FilterOperator=ua.FilterOperator.IsNull,
                                   FilterOperands=[ua.LiteralOperand(Value=ua.Variant(1))])])
    return evfilter


async def test_an_event_filter_that_would_cost_every_event_dearly_is_refused_at_creation(host: ServerHost) -> None:
    """asyncua took a where clause whose element refers to itself (1.4 ms of recursion for every
    event and item), thousands of elements or select clauses, and failed the whole request for an
    event item without a filter."""
    many_selects = of_type(I.BaseEventType)
    many_selects.SelectClauses = many_selects.SelectClauses * (MAX_SELECT_CLAUSES + 1)
    async with Client(host.endpoint, timeout=5) as client:
        sub = await client.create_subscription(0, Collect())
        codes = []
        for items in ([referring(0), referring(1, 0), referring(*range(1, MAX_WHERE_ELEMENTS + 1)), referring(1)], [many_selects, None]):
            params = ua.CreateMonitoredItemsParameters(SubscriptionId=sub.subscription_id,
                                                       ItemsToCreate=[item(f) for f in items])
            codes += [r.StatusCode.value for r in await client.uaclient.create_monitored_items(params)]
        bad = ua.StatusCodes.BadEventFilterInvalid
        assert codes == [bad, bad, bad, ua.StatusCodes.Good, bad, bad]  # Not(IsNull(1)) points forward: made


async def test_a_modified_event_filter_is_checked_and_its_where_clause_applies(host: ServerHost) -> None:
    """asyncua took any new filter without looking, kept the where clause of the item's creation,
    and answered Good for an item that does not exist."""
    server = host.server
    generator = await server.get_event_generator(ua.NodeId(I.BaseEventType), server.nodes.server)
    collected = Collect()
    async with Client(host.endpoint, timeout=5) as client:
        sub = await client.create_subscription(0, collected)
        mid = await sub.subscribe_events(client.nodes.server, evfilter=of_type(I.BaseEventType))

        async def modify(evfilter: object, item_id: int = mid) -> int:
            request = ua.MonitoredItemModifyRequest(MonitoredItemId=item_id, RequestedParameters=ua.MonitoringParameters(
                ClientHandle=0, QueueSize=10, Filter=evfilter))
            results = await client.uaclient.modify_monitored_items(ua.ModifyMonitoredItemsParameters(
                SubscriptionId=sub.subscription_id, ItemsToModify=[request]))
            return int(results[0].StatusCode.value)

        async def delivered() -> int:
            before = len(collected.events)
            await generator.trigger(message="count me")
            await asyncio.sleep(0.3)
            return len(collected.events) - before

        assert await delivered() == 1
        assert await modify(referring(0)) == ua.StatusCodes.BadEventFilterInvalid
        assert await delivered() == 1  # the item kept its filter
        assert await modify(of_type(I.TripAlarmType)) == ua.StatusCodes.Good
        assert await delivered() == 0  # the new where clause applies
        assert await modify(of_type(I.BaseEventType), item_id=mid + 1000) == ua.StatusCodes.BadMonitoredItemIdInvalid


async def test_a_user_holds_at_most_its_quota_of_event_items(devices_dir: Path) -> None:
    """Every event is offered to every event item on its notifiers (filter and fields: up to 0.8 ms
    an item at the filter limits), so their number is a user's quota, not only the per-node one."""
    async with DeviceServer(load_device(devices_dir / "station.yaml")) as station, \
            Client(station.endpoint, timeout=5) as client:
        notifiers = [ua.NodeId(I.Server), station.nodes.root, *(s.root for s in station.nodes.skills.values())]
        sub = await client.create_subscription(0, Collect())
        requests = []
        for n in range(DEFAULT_LIMITS.max_event_items_per_user + 1):
            request = item(of_type(I.BaseEventType), handle=n)
            request.ItemToMonitor.NodeId = notifiers[n % len(notifiers)]
            requests.append(request)
        results = await client.uaclient.create_monitored_items(ua.CreateMonitoredItemsParameters(
            SubscriptionId=sub.subscription_id, ItemsToCreate=requests))
        assert [r.StatusCode.value for r in results] == [ua.StatusCodes.Good] * DEFAULT_LIMITS.max_event_items_per_user \
            + [ua.StatusCodes.BadTooManyMonitoredItems]
        async with Client(station.endpoint, timeout=5) as other:  # open mode: another connection, another user
            assert await (await other.create_subscription(0, Collect())).subscribe_events(other.nodes.server)
