"""A hostile client against real ``serve`` processes, open and secure (issue: secure mode that holds).

Each test is named after the hole it pins. The attacker is a raw asyncua client that sends requests
with whatever authentication token and subscription ids it likes; the victim is a well-behaved
client, and after every refused attack the victim's session, subscription and the device's state
are checked to be exactly as they were.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import AsyncIterator

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.ua.ua_binary import struct_to_binary, uatcp_to_binary
from asyncua.ua.uaerrors import UaStatusCodeError
from hostile import (
    USERS,
    Cell,
    activate_request,
    ask,
    cell,
    latency,
    node,
    read_request,
    station_ns,
    token_of,
)

from opcua_skills.server.limits import DEFAULT_LIMITS

S = ua.StatusCodes
LIMITS = DEFAULT_LIMITS

pytestmark = pytest.mark.timeout(120)


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def rig(tmp_path_factory: pytest.TempPathFactory) -> AsyncIterator[Cell]:
    async with cell(tmp_path_factory.mktemp("hostile")) as served:
        yield served


def code(info: pytest.ExceptionInfo[UaStatusCodeError]) -> int:
    return int(info.value.code)


class Changes:
    """A subscription handler that queues the values of its data changes."""

    def __init__(self) -> None:
        self.queue: asyncio.Queue[object] = asyncio.Queue()

    def datachange_notification(self, _node: object, value: object, _data: object) -> None:
        self.queue.put_nowait(value)

    async def next(self) -> object:
        return await asyncio.wait_for(self.queue.get(), 5)


async def victim_still_served(victim: Client) -> None:
    """The victim's own session still reads, on its own connection."""
    ns = await station_ns(victim)
    await victim.get_node(node(ns, "Skills.Move.StateCur")).read_value()


# -- 1. sessions bound to their secure channel ---------------------------------------------------


async def test_session_tokens_are_unguessable(rig: Cell) -> None:
    """asyncua numbered tokens i=1001, 1002, ...: the victim's was one guess away."""
    async with rig.session() as a, rig.session() as b:
        for client in (a, b):
            token = token_of(client)
            assert token.NodeIdType is ua.NodeIdType.ByteString and len(token.Identifier) == 32
        assert token_of(a) != token_of(b)
        attacker = await rig.channel(rig.open)
        try:
            guesses = [ua.NodeId(n) for n in range(1000, 1100)]
            guesses.append(ua.NodeId(bytes(token_of(a).Identifier[:-1]) + b"\0", 0, ua.NodeIdType.ByteString))
            for guess in guesses:
                with pytest.raises(UaStatusCodeError) as info:
                    await ask(attacker, read_request(ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)),
                              ua.ReadResponse, guess)
                assert code(info) == S.BadSessionIdInvalid
        finally:
            attacker.disconnect_socket()


@pytest.mark.parametrize("mode", ["open", "secure"])
async def test_takeover_over_a_none_channel_is_refused_and_undone_nothing(rig: Cell, mode: str) -> None:
    """asyncua attached the victim's session to the attacker's connection before any check."""
    user = "erik" if mode == "secure" else None
    async with rig.session(user) as victim:
        ns = await station_ns(victim)
        changes = Changes()
        sub = await victim.create_subscription(0, changes)
        await sub.subscribe_data_change(victim.get_node(node(ns, "Skills.Move.ParameterSet.Target")))
        await changes.next()
        served = rig.secure if mode == "secure" else rig.open
        attacker = await rig.channel(served)
        try:
            with pytest.raises(UaStatusCodeError) as info:
                await ask(attacker, activate_request(), ua.ActivateSessionResponse, token_of(victim))
            assert code(info) == S.BadSecurityModeInsufficient
            write = ua.WriteRequest()
            write.Parameters.NodesToWrite = [ua.WriteValue(
                NodeId=node(ns, "Skills.Move.ParameterSet.Target"), AttributeId=ua.AttributeIds.Value,
                Value=ua.DataValue(ua.Variant(55.0, ua.VariantType.Double)))]
            for request, response in ((write, ua.WriteResponse), (ua.PublishRequest(), ua.PublishResponse),
                                      (ua.CloseSessionRequest(), ua.CloseSessionResponse)):
                with pytest.raises(UaStatusCodeError) as info:
                    await ask(attacker, request, response, token_of(victim))
                assert code(info) == S.BadSessionIdInvalid
        finally:
            attacker.disconnect_socket()
        target = victim.get_node(node(ns, "Skills.Move.ParameterSet.Target"))
        assert await target.read_value() != 55.0
        value = 7.0 if mode == "open" else 8.0
        await target.write_value(ua.Variant(value, ua.VariantType.Double))
        while (seen := await changes.next()) != value:
            assert seen != 55.0
        await sub.delete()


async def test_takeover_with_an_untrusted_certificate_is_refused(rig: Cell) -> None:
    """An encrypted channel with a certificate nobody trusts is refused when it is opened."""
    async with rig.session("erik") as victim:
        with pytest.raises(Exception):  # noqa: B017 - the server closes the connection: asyncua reports it variously
            attacker = await rig.channel(rig.secure, app="stranger")
            try:
                await ask(attacker, activate_request("erik", "guess"), ua.ActivateSessionResponse, token_of(victim))
            finally:
                attacker.disconnect_socket()
        await victim_still_served(victim)


async def test_an_untrusted_certificate_is_refused_before_the_server_decrypts_anything(rig: Cell) -> None:
    """An OPN with a certificate nobody trusts and a body that is no ciphertext at all: refused
    from its clear header with BadCertificateUntrusted. Before, asyncua first ran the private-key
    decryption (and failed on the garbage), so every such attempt cost the server an RSA operation."""
    url = rig.secure.endpoint.removeprefix("opc.tcp://").rstrip("/")
    host, port = url.rsplit(":", 1)
    stranger = (rig.state / "stranger" / "pki" / "own" / "cert.der").read_bytes()
    reader, writer = await asyncio.open_connection(host, int(port))
    try:
        hello = ua.Hello()
        hello.EndpointUrl = rig.secure.endpoint
        writer.write(uatcp_to_binary(ua.MessageType.Hello, hello))
        ack = await asyncio.wait_for(reader.readexactly(8), 5)
        await asyncio.wait_for(reader.readexactly(int.from_bytes(ack[4:8], "little") - 8), 5)
        algohdr = ua.AsymmetricAlgorithmHeader()
        algohdr.SecurityPolicyURI = "http://opcfoundation.org/UA/SecurityPolicy#Basic256Sha256"
        algohdr.SenderCertificate = stranger
        algohdr.ReceiverCertificateThumbPrint = b"\x00" * 20
        body = (0).to_bytes(4, "little") + struct_to_binary(algohdr) + b"\x5a" * 512  # channel 0, then no ciphertext
        writer.write(b"OPNF" + (8 + len(body)).to_bytes(4, "little") + body)
        answer = await asyncio.wait_for(reader.readexactly(12), 5)
        assert answer[:4] == b"ERRF"
        assert int.from_bytes(answer[8:12], "little") == ua.StatusCodes.BadCertificateUntrusted
    finally:
        writer.close()


async def test_takeover_over_a_trusted_channel_with_a_wrong_password_is_refused(rig: Cell) -> None:
    """Another trusted application's channel may not adopt the victim's session, password or not."""
    async with rig.session("ada") as victim:
        attacker = await rig.channel(rig.secure, app="intruder", user="olga")
        try:
            for user, password in (("ada", "wrong-password"), ("ada", USERS["ada"][0]), ("olga", USERS["olga"][0])):
                with pytest.raises(UaStatusCodeError) as info:
                    await ask(attacker, activate_request(user, password), ua.ActivateSessionResponse,
                              token_of(victim))
                assert code(info) == S.BadSecurityChecksFailed
            ns = await station_ns(victim)
            with pytest.raises(UaStatusCodeError) as info:
                await ask(attacker, read_request(node(ns, "State.Position")), ua.ReadResponse, token_of(victim))
            assert code(info) == S.BadSessionIdInvalid
        finally:
            attacker.disconnect_socket()
        await victim_still_served(victim)


async def test_a_session_moves_only_with_its_own_certificate_nonce_and_user(rig: Cell) -> None:
    """Part 4 5.6.3: the victim's own application may move its session to a new channel, with a
    signature over the session's nonce and the same user's password; a wrong password or another
    user's identity is refused and leaves the session where it was."""
    async with rig.session("erik") as victim:
        ns = await station_ns(victim)
        mover = await rig.channel(rig.secure, app="victim", user="erik")
        try:
            mover._server_nonce = victim._server_nonce
            mover._policy_ids = victim._policy_ids
            protocol = mover.uaclient.protocol
            assert protocol is not None
            for user, password, refused in (("erik", "wrong-password", S.BadUserAccessDenied),
                                            ("olga", USERS["olga"][0], S.BadIdentityChangeNotSupported)):
                protocol.authentication_token = token_of(victim)
                with pytest.raises(UaStatusCodeError) as info:
                    await mover.activate_session(user, password)
                assert code(info) == refused
                await victim_still_served(victim)
            protocol.authentication_token = token_of(victim)
            await mover.activate_session("erik", USERS["erik"][0])
            moved = await ask(mover, read_request(node(ns, "State.Position")), ua.ReadResponse)
            assert moved.Results[0].StatusCode.is_good()
            with pytest.raises(UaStatusCodeError) as info:
                await victim.get_node(node(ns, "State.Position")).read_value()
            assert code(info) == S.BadSessionIdInvalid, "the old channel lost the session that moved"
        finally:
            mover.disconnect_socket()


async def test_a_session_naming_another_applications_certificate_is_refused(rig: Cell) -> None:
    """CreateSession's ClientCertificate must be the channel's own (asyncua validated only the named one)."""
    victim_cert = (rig.state / "victim" / "pki" / "own" / "cert.der").read_bytes()
    attacker = await rig.channel(rig.secure, app="intruder", user="olga")
    try:
        create = ua.CreateSessionRequest()
        create.Parameters = ua.CreateSessionParameters(ClientNonce=b"0" * 32, SessionName="forged",
                                                       ClientCertificate=victim_cert)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(attacker, create, ua.CreateSessionResponse)
        assert code(info) == S.BadCertificateInvalid
    finally:
        attacker.disconnect_socket()


async def test_close_session_acts_only_on_the_callers_own_session(rig: Cell) -> None:
    async with rig.session() as victim, rig.session() as attacker:
        with pytest.raises(UaStatusCodeError) as info:
            await ask(attacker, ua.CloseSessionRequest(), ua.CloseSessionResponse, token_of(victim))
        assert code(info) == S.BadSessionIdInvalid
        await victim_still_served(victim)


# -- 2. subscriptions owned by their session -----------------------------------------------------


async def test_subscription_services_on_another_sessions_ids_are_refused(rig: Cell) -> None:
    """asyncua let any session transfer, pause, edit, delete and republish anyone's subscription."""
    async with rig.session("erik") as victim, rig.session("olga", app="intruder") as attacker:
        ns = await station_ns(victim)
        changes = Changes()
        sub = await victim.create_subscription(0, changes)
        target = victim.get_node(node(ns, "Skills.Move.ParameterSet.Target"))
        handle = await sub.subscribe_data_change(target)
        await changes.next()
        sid = sub.subscription_id
        item = ua.MonitoredItemCreateRequest()
        item.ItemToMonitor = ua.ReadValueId(NodeId=node(ns, "State.Position"), AttributeId=ua.AttributeIds.Value)
        item.MonitoringMode = ua.MonitoringMode.Reporting
        item.RequestedParameters = ua.MonitoringParameters(ClientHandle=99, QueueSize=1)
        requests: list[tuple[object, type, str]] = []
        create = ua.CreateMonitoredItemsRequest()
        create.Parameters = ua.CreateMonitoredItemsParameters(SubscriptionId=sid, ItemsToCreate=[item])
        modify = ua.ModifyMonitoredItemsRequest()
        modify.Parameters = ua.ModifyMonitoredItemsParameters(SubscriptionId=sid, ItemsToModify=[
            ua.MonitoredItemModifyRequest(MonitoredItemId=handle, RequestedParameters=ua.MonitoringParameters())])
        delete_items = ua.DeleteMonitoredItemsRequest()
        delete_items.Parameters = ua.DeleteMonitoredItemsParameters(SubscriptionId=sid, MonitoredItemIds=[handle])
        mode = ua.SetMonitoringModeRequest()
        mode.Parameters = ua.SetMonitoringModeParameters(SubscriptionId=sid, MonitoringMode=ua.MonitoringMode.Disabled,
                                                         MonitoredItemIds=[handle])
        modify_sub = ua.ModifySubscriptionRequest()
        modify_sub.Parameters = ua.ModifySubscriptionParameters(SubscriptionId=sid)
        republish = ua.RepublishRequest()
        republish.Parameters = ua.RepublishParameters(SubscriptionId=sid, RetransmitSequenceNumber=1)
        requests = [(create, ua.CreateMonitoredItemsResponse, "fault"), (modify, ua.ModifyMonitoredItemsResponse, "fault"),
                    (delete_items, ua.DeleteMonitoredItemsResponse, "fault"), (mode, ua.SetMonitoringModeResponse, "fault"),
                    (modify_sub, ua.ModifySubscriptionResponse, "fault"), (republish, ua.RepublishResponse, "fault")]
        for request, response, _ in requests:
            with pytest.raises(UaStatusCodeError) as info:
                await ask(attacker, request, response)
            assert code(info) == S.BadSubscriptionIdInvalid, type(request).__name__
        publishing = ua.SetPublishingModeRequest()
        publishing.Parameters = ua.SetPublishingModeParameters(PublishingEnabled=False, SubscriptionIds=[sid])
        assert (await ask(attacker, publishing, ua.SetPublishingModeResponse)).Parameters.Results[0].value == \
            S.BadSubscriptionIdInvalid
        delete = ua.DeleteSubscriptionsRequest()
        delete.Parameters = ua.DeleteSubscriptionsParameters(SubscriptionIds=[sid])
        assert (await ask(attacker, delete, ua.DeleteSubscriptionsResponse)).Results[0].value == S.BadSubscriptionIdInvalid
        transfer = ua.TransferSubscriptionsRequest()
        transfer.Parameters = ua.TransferSubscriptionsParameters(SubscriptionIds=[sid], SendInitialValues=True)
        moved = await ask(attacker, transfer, ua.TransferSubscriptionsResponse)
        assert moved.Parameters.Results[0].StatusCode.value == S.BadUserAccessDenied
        publish = ua.PublishRequest()
        publish.Parameters.SubscriptionAcknowledgements = [ua.SubscriptionAcknowledgement(SubscriptionId=sid,
                                                                                          SequenceNumber=1)]
        with pytest.raises(UaStatusCodeError) as info:  # the attacker has no subscription of its own
            await ask(attacker, publish, ua.PublishResponse)
        assert code(info) == S.BadNoSubscription
        # the victim's subscription still reports, item and publishing untouched
        await target.write_value(ua.Variant(31.0, ua.VariantType.Double))
        while await changes.next() != 31.0:
            pass
        await sub.delete()


class Statuses(Changes):
    """Data changes, and the status changes of the subscription, each in its own queue."""

    def __init__(self) -> None:
        super().__init__()
        self.statuses: asyncio.Queue[ua.StatusChangeNotification] = asyncio.Queue()

    def status_change_notification(self, status: ua.StatusChangeNotification) -> None:
        self.statuses.put_nowait(status)


async def test_the_session_a_subscription_leaves_is_told_it_was_transferred(rig: Cell) -> None:
    """Part 4 5.13.7: asyncua moved a subscription and told the session it left nothing; that
    session now gets Good_SubscriptionTransferred on its next Publish, the new one the changes."""
    async with rig.session("erik") as old, rig.session("erik") as new:
        ns = await station_ns(old)
        changes = Statuses()
        sub = await old.create_subscription(20, changes)
        target = old.get_node(node(ns, "Skills.Move.ParameterSet.Target"))
        await sub.subscribe_data_change(target)
        await changes.next()
        transfer = ua.TransferSubscriptionsRequest()
        transfer.Parameters = ua.TransferSubscriptionsParameters(SubscriptionIds=[sub.subscription_id],
                                                                 SendInitialValues=False)
        moved = await ask(new, transfer, ua.TransferSubscriptionsResponse)
        assert moved.Parameters.Results[0].StatusCode.is_good()
        status = await asyncio.wait_for(changes.statuses.get(), 5)
        assert status.Status.value == S.GoodSubscriptionTransferred
        await target.write_value(ua.Variant(42.0, ua.VariantType.Double))
        seen: list[object] = []
        async with asyncio.timeout(5):  # the changes now reach the session it moved to
            while 42.0 not in seen:
                published = await ask(new, ua.PublishRequest(), ua.PublishResponse)
                assert published.Parameters.SubscriptionId == sub.subscription_id
                for data in published.Parameters.NotificationMessage.NotificationData:
                    seen += [item.Value.Value.Value for item in getattr(data, "MonitoredItems", [])]
        assert changes.queue.empty(), "the old session got none of them"
        with pytest.raises(UaStatusCodeError) as info:
            await ask(old, ua.PublishRequest(), ua.PublishResponse)
        assert code(info) == S.BadNoSubscription


async def test_publish_requests_are_answered_once_the_last_subscription_is_gone(rig: Cell) -> None:
    """asyncua left queued Publish requests unanswered after DeleteSubscriptions."""
    async with rig.session() as client:
        create = ua.CreateSubscriptionRequest()
        create.Parameters = ua.CreateSubscriptionParameters(RequestedPublishingInterval=1000,
                                                            RequestedMaxKeepAliveCount=100, PublishingEnabled=True)
        sid = (await ask(client, create, ua.CreateSubscriptionResponse)).Parameters.SubscriptionId
        first = await asyncio.wait_for(ask(client, ua.PublishRequest(), ua.PublishResponse), 3)  # a keep-alive
        assert first.Parameters.SubscriptionId == sid
        waiting = asyncio.ensure_future(ask(client, ua.PublishRequest(), ua.PublishResponse))
        await asyncio.sleep(0.2)
        assert not waiting.done()
        delete = ua.DeleteSubscriptionsRequest()
        delete.Parameters = ua.DeleteSubscriptionsParameters(SubscriptionIds=[sid])
        assert (await ask(client, delete, ua.DeleteSubscriptionsResponse)).Results[0].is_good()
        with pytest.raises(UaStatusCodeError) as info:
            await asyncio.wait_for(waiting, 3)
        assert code(info) == S.BadNoSubscription


# -- 3. quotas per client ------------------------------------------------------------------------


async def _read_state(client: Client) -> None:
    await client.nodes.server_state.read_value()


RATIO_BOUND = 5.0  # a good client's median latency with an attacker at its quota, against without
SLACK_S = 0.002  # what a loaded two-core machine adds to a sub-millisecond read anyway


async def still_fast(good: Client, quiet: float, what: str) -> None:
    attacked = await latency(lambda: _read_state(good))
    print(f"good read: {quiet * 1e3:.2f} ms quiet, {attacked * 1e3:.2f} ms with {what}")
    assert attacked < RATIO_BOUND * quiet + SLACK_S, what


async def test_one_connection_at_its_session_quota_refuses_no_other(rig: Cell) -> None:
    """asyncua's 1000 sessions were one cap for everyone: one connection made them all."""
    async with rig.session() as good:
        quiet = await latency(lambda: _read_state(good))
    attacker = await rig.channel(rig.open)
    try:
        tokens = []
        for n in range(LIMITS.max_sessions_per_connection + 1):
            create = ua.CreateSessionRequest()
            create.Parameters = ua.CreateSessionParameters(ClientNonce=b"0" * 32, SessionName=f"s{n}",
                                                           RequestedSessionTimeout=600_000)
            if n < LIMITS.max_sessions_per_connection:
                created = await ask(attacker, create, ua.CreateSessionResponse)
                assert created.Parameters.RevisedSessionTimeout <= LIMITS.max_session_timeout_s * 1000
                tokens.append(created.Parameters.AuthenticationToken)
                await ask(attacker, activate_request(), ua.ActivateSessionResponse, tokens[-1])
            else:
                with pytest.raises(UaStatusCodeError) as info:
                    await ask(attacker, create, ua.CreateSessionResponse)
                assert code(info) == S.BadTooManySessions
        for token in tokens:  # each of the connection's sessions is served by its own token
            assert (await ask(attacker, read_request(ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)),
                              ua.ReadResponse, token)).Results[0].StatusCode.is_good()
        async with rig.session() as good:
            await still_fast(good, quiet, "a connection at its session quota")
    finally:
        attacker.disconnect_socket()


async def test_one_user_at_their_session_quota_refuses_no_other_user(rig: Cell) -> None:
    async with rig.session("otto") as good:
        quiet = await latency(lambda: _read_state(good))
    held: list[Client] = []
    try:  # two sessions on each connection: 16 connections from one address would meet its cap
        for _ in range(LIMITS.max_sessions_per_user // LIMITS.max_sessions_per_connection):
            held.append(client := await rig.channel(rig.secure, app="victim", user="olga"))
            for _ in range(LIMITS.max_sessions_per_connection):
                await client.create_session()
                await client.activate_session("olga", USERS["olga"][0])
        with pytest.raises(UaStatusCodeError) as info:
            async with rig.session("olga"):
                pass
        assert code(info) == S.BadTooManySessions
        async with rig.session("otto") as good:
            await still_fast(good, quiet, "another user at their session quota")
    finally:
        for client in held:
            client.disconnect_socket()


async def test_one_session_at_its_subscription_quota_refuses_no_other(rig: Cell) -> None:
    """asyncua's 1000 subscriptions were one cap for everyone."""
    async with rig.session() as attacker, rig.session() as good:
        quiet = await latency(lambda: _read_state(good))
        create = ua.CreateSubscriptionRequest()
        create.Parameters = ua.CreateSubscriptionParameters(RequestedPublishingInterval=0, PublishingEnabled=True)
        for _ in range(LIMITS.max_subscriptions_per_session):
            await ask(attacker, create, ua.CreateSubscriptionResponse)
        with pytest.raises(UaStatusCodeError) as info:
            await ask(attacker, create, ua.CreateSubscriptionResponse)
        assert code(info) == S.BadTooManySubscriptions
        assert (await ask(good, create, ua.CreateSubscriptionResponse)).Parameters.SubscriptionId
        await still_fast(good, quiet, "another client's subscriptions at their quota")


async def test_monitored_items_on_one_node_are_capped_and_queues_revised(rig: Cell) -> None:
    """40 000 items with queue size 2^32-1 on the node a good client writes slowed its write 500x."""
    async with rig.session() as good:
        ns = await station_ns(good)
        target = good.get_node(node(ns, "Skills.Move.ParameterSet.Target"))

        async def write() -> None:
            await target.write_value(ua.Variant(12.0, ua.VariantType.Double))

        quiet = await latency(write)
        async with rig.session() as attacker:
            create = ua.CreateSubscriptionRequest()
            create.Parameters = ua.CreateSubscriptionParameters(RequestedPublishingInterval=0, PublishingEnabled=True)
            sid = (await ask(attacker, create, ua.CreateSubscriptionResponse)).Parameters.SubscriptionId
            items = []
            for n in range(LIMITS.max_operations_per_request):
                item = ua.MonitoredItemCreateRequest()
                item.ItemToMonitor = ua.ReadValueId(NodeId=target.nodeid, AttributeId=ua.AttributeIds.Value)
                item.MonitoringMode = ua.MonitoringMode.Reporting
                item.RequestedParameters = ua.MonitoringParameters(ClientHandle=n, QueueSize=2**32 - 1)
                items.append(item)
            request = ua.CreateMonitoredItemsRequest()
            request.Parameters = ua.CreateMonitoredItemsParameters(SubscriptionId=sid, ItemsToCreate=items)
            results = (await ask(attacker, request, ua.CreateMonitoredItemsResponse)).Results
            accepted = [r for r in results if r.StatusCode.is_good()]
            assert len(accepted) == LIMITS.max_monitored_items_per_node
            assert all(r.RevisedQueueSize <= LIMITS.max_queue_size for r in accepted)
            assert {r.StatusCode.value for r in results if not r.StatusCode.is_good()} == {S.BadTooManyMonitoredItems}
            request.Parameters.ItemsToCreate = items * 2
            with pytest.raises(UaStatusCodeError) as info:
                await ask(attacker, request, ua.CreateMonitoredItemsResponse)
            assert code(info) == S.BadTooManyOperations
            attacked = await latency(write)
        print(f"good write: {quiet * 1e3:.2f} ms quiet, {attacked * 1e3:.2f} ms with the attacker's items")
        assert attacked < RATIO_BOUND * quiet + SLACK_S


async def test_a_long_browse_does_not_stall_other_clients(rig: Cell) -> None:
    """One Browse of 1000 nodes blocked the loop for about 3 s; one over the cap is refused.

    The attacker runs on its own thread and event loop, so that decoding its large answer does not
    stall the test's loop, and the good client's latency is the server's alone."""
    heavy = ua.BrowseDescription(NodeId=ua.NodeId(ua.ObjectIds.BaseObjectType), BrowseDirection=ua.BrowseDirection.Both,
                                 ReferenceTypeId=ua.NodeId(ua.ObjectIds.References), IncludeSubtypes=True,
                                 ResultMask=63)
    browse = ua.BrowseRequest()

    async def attack(nodes: int) -> ua.BrowseResponse:
        async with rig.session(timeout=60) as attacker:
            browse.Parameters.NodesToBrowse = [heavy] * nodes
            return await ask(attacker, browse, ua.BrowseResponse)

    with pytest.raises(UaStatusCodeError) as info:
        await attack(LIMITS.max_nodes_per_browse + 1)
    assert code(info) == S.BadTooManyOperations
    async with rig.session() as good:
        quiet = await latency(lambda: _read_state(good))
        long_browse = asyncio.ensure_future(asyncio.to_thread(asyncio.run, attack(LIMITS.max_nodes_per_browse)))
        await asyncio.sleep(0.1)
        during: list[float] = []
        while not long_browse.done():
            started = asyncio.get_running_loop().time()
            await _read_state(good)
            during.append(asyncio.get_running_loop().time() - started)
        answer = await long_browse
    assert len(answer.Results) == LIMITS.max_nodes_per_browse
    started = time.perf_counter()
    struct_to_binary(answer)  # the one piece the server cannot slice: encoding its answer
    encoding = time.perf_counter() - started
    assert len(during) >= 5, "the browse ended before the good client could read beside it: make it heavier"
    median, slowest = sorted(during)[len(during) // 2], max(during)
    print(f"good read: {quiet * 1e3:.2f} ms quiet; during the browse median {median * 1e3:.2f} ms, "
          f"slowest {slowest * 1e3:.2f} ms ({len(during)} reads); the answer encodes in {encoding * 1e3:.1f} ms")
    # a read that arrives mid-slice waits for that slice (slice_s of the browse's work) to end
    assert median < RATIO_BOUND * quiet + 4 * LIMITS.slice_s, "a good client's reads queued behind the long browse"
    # before slicing, 250 such nodes held the loop for about 0.65 s at once; the answer's encoding is
    # the one piece left, and a loaded machine may stretch it
    assert slowest < 10 * encoding + 0.1, "the browse held the loop much longer than encoding its answer"


async def test_sessions_never_activated_are_freed_with_their_connection(rig: Cell) -> None:
    """3000 CreateSessions stayed registered (and +6 MB) after their connections closed."""
    before = rig.open.rss_kib()
    tokens: list[ua.NodeId] = []
    for _ in range(150):
        attacker = await rig.channel(rig.open)
        try:
            for n in range(LIMITS.max_sessions_per_connection):
                create = ua.CreateSessionRequest()
                create.Parameters = ua.CreateSessionParameters(ClientNonce=b"0" * 32, SessionName=f"s{n}")
                tokens.append((await ask(attacker, create, ua.CreateSessionResponse)).Parameters.AuthenticationToken)
        finally:
            attacker.disconnect_socket()
    await asyncio.sleep(0.5)
    probe = await rig.channel(rig.open)
    try:
        for token in tokens[:: len(tokens) // 20]:
            with pytest.raises(UaStatusCodeError) as info:
                await ask(probe, activate_request(), ua.ActivateSessionResponse, token)
            assert code(info) == S.BadSessionIdInvalid, "the session was freed with its connection"
    finally:
        probe.disconnect_socket()
    grown = rig.open.rss_kib() - before
    print(f"RSS after {len(tokens)} abandoned sessions: {grown:+d} KiB")
    assert grown < 4096


# -- 4. no model editing from the wire -----------------------------------------------------------


def _node_management() -> list[tuple[object, type]]:
    add = ua.AddNodesRequest()
    add.Parameters.NodesToAdd = [ua.AddNodesItem(
        ParentNodeId=ua.NodeId(ua.ObjectIds.ObjectsFolder), ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes),
        RequestedNewNodeId=ua.NodeId("Intruder", 1), BrowseName=ua.QualifiedName("Intruder", 1),
        NodeClass=ua.NodeClass.Object, TypeDefinition=ua.NodeId(ua.ObjectIds.BaseObjectType))]
    delete = ua.DeleteNodesRequest()
    delete.Parameters.NodesToDelete = [ua.DeleteNodesItem(NodeId=ua.NodeId(ua.ObjectIds.Server_ServerStatus),
                                                          DeleteTargetReferences=True)]
    add_ref = ua.AddReferencesRequest()
    add_ref.Parameters.ReferencesToAdd = [ua.AddReferencesItem(
        SourceNodeId=ua.NodeId(ua.ObjectIds.ObjectsFolder), ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes),
        IsForward=True, TargetNodeId=ua.NodeId(ua.ObjectIds.Server), TargetNodeClass=ua.NodeClass.Object)]
    delete_ref = ua.DeleteReferencesRequest()
    delete_ref.Parameters.ReferencesToDelete = [ua.DeleteReferencesItem(
        SourceNodeId=ua.NodeId(ua.ObjectIds.ObjectsFolder), ReferenceTypeId=ua.NodeId(ua.ObjectIds.Organizes),
        IsForward=True, TargetNodeId=ua.NodeId(ua.ObjectIds.Server), DeleteBidirectional=True)]
    return [(add, ua.AddNodesResponse), (delete, ua.DeleteNodesResponse), (add_ref, ua.AddReferencesResponse),
            (delete_ref, ua.DeleteReferencesResponse)]


@pytest.mark.parametrize("user", [None, "ada"])
async def test_node_management_is_refused_for_everyone(rig: Cell, user: str | None) -> None:
    """As asyncua's ``admin``, AddNodes, DeleteNodes, AddReferences and DeleteReferences succeeded.

    No client is an asyncua Admin any more, so the request-type rules refuse them
    (``BadUserAccessDenied``); our sessions would answer ``BadServiceUnsupported`` behind them."""
    async with rig.session(user) as client:
        for request, response in _node_management():
            with pytest.raises(UaStatusCodeError) as info:
                await ask(client, request, response)
            assert code(info) == S.BadUserAccessDenied, type(request).__name__
        assert (await client.nodes.server.read_browse_name()).Name == "Server"
        assert ua.NodeId(ua.ObjectIds.Server) in [c.nodeid for c in await client.nodes.objects.get_children()]


async def test_the_user_name_admin_means_nothing_in_open_mode(rig: Cell) -> None:
    """asyncua's default user manager made ``admin`` with any password an Admin."""
    client = Client(rig.open.endpoint, timeout=5)
    client.set_user("admin")
    client.set_password("anything")
    with pytest.raises(UaStatusCodeError) as info:
        await client.connect()
    client.disconnect_socket()
    assert code(info) == S.BadIdentityTokenRejected


SERVER_OWNED = ["Skills.Move.StateCur", "Skills.Move.CurrentState", "Skills.Move.Result", "Conditions.AtTarget",
                "Conditions.AtTarget.Expression", "Skills.Move.ParameterSet.Target.EURange",
                "Skills.Move.Start.InputArguments", "State.Position"]


@pytest.mark.parametrize("user", [None, "olga", "otto", "erik", "ada"])
async def test_server_owned_values_and_other_attributes_are_read_only_for_every_role(rig: Cell,
                                                                                     user: str | None) -> None:
    """As ``admin``: StateCur's AccessLevel 1->3, a method's Executable False, 55 of 56 server values."""
    async with rig.session(user, secure=user is not None) as client:
        ns = await station_ns(client)
        standard = [ua.NodeId(ua.ObjectIds.Server_ServerStatus), ua.NodeId(ua.ObjectIds.Server_NamespaceArray)]
        targets = [node(ns, path) for path in SERVER_OWNED] + standard
        attributes = [ua.AttributeIds.Value, ua.AttributeIds.AccessLevel, ua.AttributeIds.DisplayName,
                      ua.AttributeIds.Executable, ua.AttributeIds.NodeClass]
        writable = node(ns, "Skills.Move.ParameterSet.Target")
        for target in targets + [writable, node(ns, "Skills.Move.Start")]:
            for attribute in attributes:
                before = (await ask(client, read_request(target, attribute=attribute), ua.ReadResponse)).Results[0]
                if not before.StatusCode.is_good() or (target == writable and attribute == ua.AttributeIds.Value):
                    continue
                write = ua.WriteRequest()
                write.Parameters.NodesToWrite = [ua.WriteValue(NodeId=target, AttributeId=attribute,
                                                               Value=ua.DataValue(before.Value))]
                status = (await ask(client, write, ua.WriteResponse)).Results[0]
                assert status.value in (S.BadNotWritable, S.BadUserAccessDenied), (target, attribute, status)
                after = (await ask(client, read_request(target, attribute=attribute), ua.ReadResponse)).Results[0]
                assert after.Value == before.Value


async def test_a_device_server_takes_no_registrations(rig: Cell) -> None:
    """RegisterServer needs no session: on a device server it filled FindServers with anyone's entries."""
    client = await rig.channel(rig.open)
    try:
        server = ua.RegisteredServer(ServerUri="urn:intruder", ProductUri="urn:intruder", IsOnline=True,
                                     ServerType=ua.ApplicationType.Server,
                                     DiscoveryUrls=["opc.tcp://127.0.0.1:1/"])
        request = ua.RegisterServerRequest()
        request.Server = server
        with pytest.raises(UaStatusCodeError) as info:
            await ask(client, request, ua.RegisterServerResponse)
        assert code(info) == S.BadServiceUnsupported
    finally:
        client.disconnect_socket()


async def test_one_connection_may_not_loop_create_session(rig: Cell) -> None:
    """Each CreateSession abandons the one never activated, so one connection could ask for new
    sessions without end (in secure mode each costs the server an RSA signature of the nonce)."""
    attacker = await rig.channel(rig.open)
    try:
        for n in range(LIMITS.max_session_creations_per_connection + 1):
            create = ua.CreateSessionRequest()
            create.Parameters = ua.CreateSessionParameters(ClientNonce=b"0" * 32, SessionName=f"loop{n}",
                                                           RequestedSessionTimeout=10_000)
            if n < LIMITS.max_session_creations_per_connection:
                await ask(attacker, create, ua.CreateSessionResponse)
            else:
                with pytest.raises(UaStatusCodeError) as info:
                    await ask(attacker, create, ua.CreateSessionResponse)
                assert code(info) == S.BadTooManySessions
    finally:
        attacker.disconnect_socket()
    async with rig.session() as good:  # a new connection is a new budget
        await victim_still_served(good)
