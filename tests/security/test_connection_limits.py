"""Connections one peer may hold (``ServerLimits``: per address, idle, unread answers).

An in-process ``ServerHost`` with small limits, raw sockets on the loopback network. Every test
peer is on 127.0.0.1, so a flood comes from another loopback address (127.0.0.2, 127.0.0.3: Linux
routes all of 127/8 to ``lo``) while the good client connects from 127.0.0.1 as usual.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
import struct
import time
from collections.abc import AsyncIterator

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.ua.ua_binary import struct_from_binary
from asyncua.ua.uaerrors import UaStatusCodeError
from hostile import ask

from opcua_skills.server import ServerHost
from opcua_skills.server import limits as limits_module
from opcua_skills.server.limits import KeyOperationBudget, ServerLimits, peer_host

pytestmark = pytest.mark.asyncio(loop_scope="module")

LIMITS = ServerLimits(max_connections=8, max_connections_per_peer=3, activation_timeout_s=1.0,
                      max_send_backlog=64 * 1024, max_retained_messages=5)
CHUNK = 65535


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def host() -> AsyncIterator[ServerHost]:
    host = ServerHost("Capped", limits=LIMITS)
    await host.start()
    try:
        yield host
    finally:
        await host.stop()


def hello(endpoint: str) -> bytes:
    url = endpoint.encode()
    body = struct.pack("<IIIII", 0, CHUNK, CHUNK, 0, 0) + struct.pack("<i", len(url)) + url
    return b"HELF" + struct.pack("<I", 8 + len(body)) + body


async def reply(reader: asyncio.StreamReader, timeout: float = 3.0) -> tuple[bytes, int | None]:
    """The type of the server's next message (b"" if it closed), and the code of an ERR."""
    try:
        async with asyncio.timeout(timeout):
            header = await reader.readexactly(8)
            body = await reader.readexactly(struct.unpack("<I", header[4:8])[0] - 8)
    except (asyncio.IncompleteReadError, ConnectionError):
        return b"", None
    kind = header[:3]
    return kind, (struct.unpack("<I", body[:4])[0] if kind == b"ERR" else None)


async def connect(host: ServerHost, source: str) -> tuple[asyncio.StreamReader, asyncio.StreamWriter]:
    return await asyncio.open_connection("127.0.0.1", host.port, local_addr=(source, 0))


async def live_connections(host: ServerHost) -> int:
    await asyncio.sleep(0.05)  # the server sees closed sockets go
    return sum(1 for p in host.server.bserver.clients if p.transport is not None and not p.transport.is_closing())


async def test_a_flood_from_one_address_is_capped_below_the_total_and_a_good_client_connects(host: ServerHost) -> None:
    flood = []
    for _ in range(10):
        flood.append(peer := await connect(host, "127.0.0.2"))
        peer[1].write(hello(host.endpoint))  # at once: an ACK comes before any idle timeout
    answers = await asyncio.gather(*(reply(reader) for reader, _ in flood))
    acked = [a for a in answers if a[0] == b"ACK"]
    assert len(acked) == LIMITS.max_connections_per_peer
    assert [a for a in answers if a not in acked] == [(b"ERR", ua.StatusCodes.BadMaxConnectionsReached)] * 7
    other = await connect(host, "127.0.0.3")  # another address has its own allowance
    other[1].write(hello(host.endpoint))
    assert (await reply(other[0]))[0] == b"ACK"
    async with Client(host.endpoint, timeout=3) as good:  # from 127.0.0.1, while the flood holds its 3
        assert await good.nodes.server_state.read_value() == ua.ServerState.Running
    for _, writer in flood + [other]:
        writer.close()


async def acked(host: ServerHost, source: str) -> tuple[asyncio.StreamReader, asyncio.StreamWriter]:
    """A raw connection from ``source`` that the server has taken (HEL answered with ACK)."""
    peer = await connect(host, source)
    peer[1].write(hello(host.endpoint))
    assert (await reply(peer[0]))[0] == b"ACK"
    return peer


async def test_a_full_server_makes_room_for_a_new_address_from_the_one_that_holds_the_most() -> None:
    """Four addresses at their cap filled the total and locked every other out. Now a newcomer
    takes the place of the oldest connection without an activated session of the biggest holder
    that holds two more than the newcomer; an activated session is never taken."""
    host = ServerHost("Fair", limits=ServerLimits(max_connections=8, max_connections_per_peer=3))
    await host.start()
    try:
        async with contextlib.AsyncExitStack() as stack:
            goods = [await stack.enter_async_context(Client(host.endpoint, timeout=3)) for _ in range(3)]  # 127.0.0.1
            held = [await acked(host, "127.0.0.2") for _ in range(3)] + [await acked(host, "127.0.0.3") for _ in range(2)]
            assert await live_connections(host) == 8
            answers = {asyncio.ensure_future(reply(reader, timeout=30)): n for n, (reader, _) in enumerate(held)}
            newcomer = await acked(host, "127.0.0.6")  # .1 holds 3 but all activated: .2's oldest goes
            done, _pending = await asyncio.wait(answers, timeout=3, return_when=asyncio.FIRST_COMPLETED)
            assert [answers[t] for t in done] == [0]
            assert done.pop().result() == (b"ERR", ua.StatusCodes.BadMaxConnectionsReached)
            assert await live_connections(host) == 8
            # .6 holds 1, .2 and .3 hold 2: no one with a connection to spare holds two more
            refused = await connect(host, "127.0.0.6")
            refused[1].write(hello(host.endpoint))
            assert await reply(refused[0]) == (b"ERR", ua.StatusCodes.BadMaxConnectionsReached)
            refused[1].close()
            for good in goods:
                assert await good.nodes.server_state.read_value() == ua.ServerState.Running
            assert [n for t, n in answers.items() if t.done()] == [0]
            for task in answers:
                task.cancel()
            for _, writer in [*held, newcomer]:
                writer.close()
    finally:
        await host.stop()


async def test_a_connection_that_never_sends_hello_is_closed_after_the_activation_timeout(host: ServerHost) -> None:
    reader, writer = await connect(host, "127.0.0.4")
    started = time.monotonic()
    kind, code = await reply(reader, timeout=LIMITS.activation_timeout_s + 2)
    waited = time.monotonic() - started
    assert (kind, code) == (b"ERR", ua.StatusCodes.BadTimeout)
    assert LIMITS.activation_timeout_s * 0.9 <= waited < LIMITS.activation_timeout_s + 1.0
    assert await reader.read() == b""
    writer.close()


async def test_a_connection_whose_session_was_closed_is_closed_once_idle(host: ServerHost) -> None:
    """asyncua checked only once, after accept: a session activated then closed kept the socket."""
    client = Client(host.endpoint, timeout=3)
    await client.connect()
    try:
        await asyncio.sleep(LIMITS.activation_timeout_s + 0.3)  # activated: the connection stays
        assert not client.uaclient.protocol.is_closed  # type: ignore[union-attr]
        await client.close_session()
        async with asyncio.timeout(LIMITS.activation_timeout_s + 1.5):
            while not client.uaclient.protocol.is_closed:  # type: ignore[union-attr]
                await asyncio.sleep(0.05)
    finally:
        client.disconnect_socket()


async def test_answers_a_client_does_not_read_are_bounded_and_none_is_lost(host: ServerHost) -> None:
    """asyncua wrote every answer to a client that does not read into memory without limit."""
    async with Client(host.endpoint, timeout=20) as client:
        protocol = client.uaclient.protocol
        assert protocol is not None and protocol.transport is not None
        sock = protocol.transport.get_extra_info("socket")
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 65536)  # the client's kernel takes little
        request = ua.ReadRequest()
        request.Parameters.NodesToRead = [ua.ReadValueId(NodeId=ua.NodeId(ua.ObjectIds.Server_NamespaceArray),
                                                         AttributeId=ua.AttributeIds.Value)] * 500
        server_side = [p for p in host.server.bserver.clients if p.peer_name == sock.getsockname()]
        assert len(server_side) == 1
        server_sock = server_side[0].transport.get_extra_info("socket")
        server_sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 65536)  # nor the server's kernel
        protocol.transport.pause_reading()
        asked = [asyncio.ensure_future(protocol.send_request(request)) for _ in range(60)]  # about 3.6 MB of answers
        await asyncio.sleep(1.0)
        held = server_side[0].transport.get_write_buffer_size()
        one_answer = 60 * 1024  # 500 values of about 120 bytes
        assert held <= LIMITS.max_send_backlog + one_answer, held
        protocol.transport.resume_reading()
        answers = await asyncio.gather(*asked)
        assert len(answers) == 60
        for data in answers:
            response = struct_from_binary(ua.ReadResponse, data)
            assert len(response.Results) == 500
            assert all(r.StatusCode.is_good() for r in response.Results)
        assert await client.nodes.server_state.read_value() == ua.ServerState.Running


async def test_notifications_never_acknowledged_are_retained_up_to_the_limit(host: ServerHost) -> None:
    """asyncua kept 5000 unacknowledged notifications per subscription for a client that never acks."""
    value = await host.server.nodes.objects.add_variable(ua.NodeId("Counter", 1), "Counter", 0)
    async with Client(host.endpoint, timeout=3) as client:
        create = ua.CreateSubscriptionRequest()
        create.Parameters = ua.CreateSubscriptionParameters(RequestedPublishingInterval=0,
                                                            RequestedMaxKeepAliveCount=100, PublishingEnabled=True)
        sid = (await ask(client, create, ua.CreateSubscriptionResponse)).Parameters.SubscriptionId
        item = ua.MonitoredItemCreateRequest()
        item.ItemToMonitor = ua.ReadValueId(NodeId=value.nodeid, AttributeId=ua.AttributeIds.Value)
        item.MonitoringMode = ua.MonitoringMode.Reporting
        item.RequestedParameters = ua.MonitoringParameters(ClientHandle=1, QueueSize=1)
        monitor = ua.CreateMonitoredItemsRequest()
        monitor.Parameters = ua.CreateMonitoredItemsParameters(SubscriptionId=sid, ItemsToCreate=[item])
        assert (await ask(client, monitor, ua.CreateMonitoredItemsResponse)).Results[0].StatusCode.is_good()
        available: list[int] = []
        for n in range(1, 3 * LIMITS.max_retained_messages):
            published = await asyncio.wait_for(ask(client, ua.PublishRequest(), ua.PublishResponse), 3)
            available = published.Parameters.AvailableSequenceNumbers
            await value.write_value(n)
        assert len(available) == LIMITS.max_retained_messages, available
        republish = ua.RepublishRequest()
        republish.Parameters = ua.RepublishParameters(SubscriptionId=sid, RetransmitSequenceNumber=1)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(client, republish, ua.RepublishResponse)
        assert info.value.code == ua.StatusCodes.BadMessageNotAvailable
        republish.Parameters.RetransmitSequenceNumber = available[-1]
        assert (await ask(client, republish, ua.RepublishResponse)).NotificationMessage.NotificationData


@pytest.mark.asyncio(loop_scope="module")
async def test_per_peer_cap_and_backlog_are_checked() -> None:
    for bad in ({"max_connections_per_peer": 0}, {"max_send_backlog": 0}, {"max_retained_messages": 0}):
        with pytest.raises(ValueError):
            ServerLimits(**bad)  # type: ignore[arg-type]


async def test_the_key_budget_allows_a_burst_then_its_rate_per_address(monkeypatch: pytest.MonkeyPatch) -> None:
    now = [1000.0]
    monkeypatch.setattr(limits_module.time, "monotonic", lambda: now[0])
    budget = KeyOperationBudget(rate=5.0)
    assert all(budget.take("10.0.0.1") for _ in range(10))  # 2 * rate at once
    assert not budget.take("10.0.0.1")
    assert budget.take("10.0.0.2")  # another address has its own
    now[0] += 0.2  # one operation refilled
    assert budget.take("10.0.0.1") and not budget.take("10.0.0.1")
    now[0] += 60
    assert sum(budget.take("10.0.0.1") for _ in range(20)) == 10  # refilled to the burst, not beyond


async def test_many_addresses_together_stay_within_the_total_key_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each address had its own budget only, so many addresses could buy RSA work without end."""
    now = [1000.0]
    monkeypatch.setattr(limits_module.time, "monotonic", lambda: now[0])
    budget = KeyOperationBudget(rate=5.0, total_rate=10.0)
    spent = sum(budget.take(f"10.0.0.{n}") for n in range(1, 11) for _ in range(10))
    assert spent == 20  # 2 * total_rate at once, though ten addresses had 10 each
    now[0] += 0.1  # one operation of the total refilled
    assert budget.take("10.0.0.9") and not budget.take("10.0.0.10")
    now[0] += 60
    assert sum(budget.take("10.0.0.1") for _ in range(20)) == 10  # the address's own bound still holds
    kept = len(budget._left)
    assert sum(budget.take(f"10.1.{n // 256}.{n % 256}") for n in range(5000)) == 10  # the rest of the total
    assert len(budget._left) == kept + 10  # the 4990 refused are not remembered: a flood of them holds nothing


async def test_addresses_are_counted_by_host_and_an_ipv6_host_by_its_64_network() -> None:
    """One IPv6 host has a whole /64 to connect from: counted per address, it had 2**64 allowances."""
    assert peer_host(("10.0.0.1", 50000)) == peer_host(("10.0.0.1", 50001)) == "10.0.0.1"
    assert peer_host(("2001:db8:1:2::5", 50000, 0, 0)) == peer_host(("2001:db8:1:2:ffff::9", 1, 0, 0)) \
        == "2001:db8:1:2::/64"
    assert peer_host(("2001:db8:1:3::5", 50000, 0, 0)) != peer_host(("2001:db8:1:2::5", 50000, 0, 0))
    assert peer_host(("::ffff:10.0.0.1", 50000, 0, 0)) == "10.0.0.1"  # a dual-stack socket's IPv4 peer
    assert peer_host(("fe80::1%lo", 50000, 0, 1)) == "fe80::/64"
    assert peer_host(("::1", 50000, 0, 0)) == "::/64"
