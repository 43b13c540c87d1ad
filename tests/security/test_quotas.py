"""Quotas that the default ``ServerLimits`` make too large to reach quickly, tested with small ones.

A Station is served in process on a ``ServerHost`` with tight limits; the clients are raw asyncua
clients on real sockets (``hostile.ask`` sends any request with any token).
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.ua.uaerrors import UaStatusCodeError
from hostile import STATION, activate_request, ask, read_request, token_of

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer
from opcua_skills.server.host import ServerHost
from opcua_skills.server.limits import ServerLimits

S = ua.StatusCodes
SMALL = ServerLimits(activation_timeout_s=1.0, max_subscriptions_per_session=3, max_subscriptions_per_user=4,
                     max_monitored_items_per_session=10, max_sessions_per_connection=2)


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def host() -> AsyncIterator[ServerHost]:
    host = ServerHost("Quotas", limits=SMALL)
    async with DeviceServer(load_device(STATION), shared=host, journal=False):
        await host.start()
        try:
            yield host
        finally:
            await host.stop()


@pytest.fixture
def endpoint(host: ServerHost) -> str:
    return host.endpoint


async def create_session(client: Client) -> ua.NodeId:
    request = ua.CreateSessionRequest()
    request.Parameters = ua.CreateSessionParameters(ClientNonce=b"0" * 32, SessionName="raw")
    token: ua.NodeId = (await ask(client, request, ua.CreateSessionResponse)).Parameters.AuthenticationToken
    return token


def subscription_request() -> ua.CreateSubscriptionRequest:
    request = ua.CreateSubscriptionRequest()
    request.Parameters = ua.CreateSubscriptionParameters(RequestedPublishingInterval=1000, PublishingEnabled=False)
    return request


async def test_a_session_never_activated_expires_within_the_activation_timeout(endpoint: str) -> None:
    """asyncua kept a connection's unactivated sessions registered for as long as it lived."""
    async with Client(endpoint, timeout=5) as client:
        waiting = await create_session(client)
        await asyncio.sleep(SMALL.activation_timeout_s + 0.5)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(client, activate_request(), ua.ActivateSessionResponse, waiting)
        assert info.value.code == S.BadSessionIdInvalid
        own = token_of(client)  # the connection's activated session is untouched
        state = ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)
        assert (await ask(client, read_request(state), ua.ReadResponse, own)).Results[0].StatusCode.is_good()


async def create_items(endpoint: str, count: int) -> list[int]:
    """Status codes of ``count`` monitored items (distinct standard nodes) asked for by one new session."""
    async with Client(endpoint, timeout=5) as client:
        sid = (await ask(client, subscription_request(), ua.CreateSubscriptionResponse)).Parameters.SubscriptionId
        items = []
        for n, identifier in enumerate(range(2254, 2254 + count)):
            item = ua.MonitoredItemCreateRequest()
            item.ItemToMonitor = ua.ReadValueId(NodeId=ua.NodeId(identifier), AttributeId=ua.AttributeIds.BrowseName)
            item.MonitoringMode = ua.MonitoringMode.Reporting
            item.RequestedParameters = ua.MonitoringParameters(ClientHandle=n, QueueSize=1)
            items.append(item)
        request = ua.CreateMonitoredItemsRequest()
        request.Parameters = ua.CreateMonitoredItemsParameters(SubscriptionId=sid, ItemsToCreate=items)
        return [r.StatusCode.value for r in (await ask(client, request, ua.CreateMonitoredItemsResponse)).Results]


async def test_monitored_items_beyond_the_session_quota_are_refused_one_by_one(endpoint: str) -> None:
    codes = await create_items(endpoint, SMALL.max_monitored_items_per_session + 5)
    assert codes[SMALL.max_monitored_items_per_session:] == [S.BadTooManyMonitoredItems] * 5
    assert S.BadTooManyMonitoredItems not in codes[:SMALL.max_monitored_items_per_session]


async def test_the_item_quota_of_a_shared_server_counts_the_devices_it_serves_not_those_stopped(
        host: ServerHost) -> None:
    """The quota is per device served: a device started on the running server counts, a stopped one no longer."""
    quota = SMALL.max_monitored_items_per_session
    second = DeviceServer(load_device(STATION).model_copy(update={"device": "Second"}), shared=host, journal=False)
    try:
        await second.start()
        assert S.BadTooManyMonitoredItems not in await create_items(host.endpoint, 2 * quota)
    finally:
        await second.stop()
    codes = await create_items(host.endpoint, 2 * quota)
    assert codes[quota:] == [S.BadTooManyMonitoredItems] * quota and S.BadTooManyMonitoredItems not in codes[:quota]


async def test_subscriptions_beyond_the_users_quota_are_refused(endpoint: str) -> None:
    """Two sessions of one anonymous connection share its per-user subscription quota."""
    async with Client(endpoint, timeout=5) as client:
        first = token_of(client)
        second = await create_session(client)
        await ask(client, activate_request(), ua.ActivateSessionResponse, second)
        for _ in range(SMALL.max_subscriptions_per_session):
            await ask(client, subscription_request(), ua.CreateSubscriptionResponse, first)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(client, subscription_request(), ua.CreateSubscriptionResponse, first)
        assert info.value.code == S.BadTooManySubscriptions
        await ask(client, subscription_request(), ua.CreateSubscriptionResponse, second)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(client, subscription_request(), ua.CreateSubscriptionResponse, second)
        assert info.value.code == S.BadTooManySubscriptions
        async with Client(endpoint, timeout=5) as other:  # another client is not counted with them
            await ask(other, subscription_request(), ua.CreateSubscriptionResponse)


async def test_an_open_mode_session_with_subscriptions_is_freed_with_its_connection(endpoint: str) -> None:
    """Only a secure session can move to a new channel, so only one may wait for its client."""
    client = Client(endpoint, timeout=5)
    await client.connect()
    token = token_of(client)
    await ask(client, subscription_request(), ua.CreateSubscriptionResponse)
    client.disconnect_socket()
    await asyncio.sleep(0.3)
    async with Client(endpoint, timeout=5) as probe:
        with pytest.raises(UaStatusCodeError) as info:
            await ask(probe, activate_request(), ua.ActivateSessionResponse, token)
        assert info.value.code == S.BadSessionIdInvalid
