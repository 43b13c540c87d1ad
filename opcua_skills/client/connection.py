"""Connection: one managed asyncua client per server, with a value cache that survives reconnects.

::

    conn = Connection("opc.tcp://127.0.0.1:4840/")
    await conn.start()                     # first connection (raises ConnectionError on timeout)
    conn.watch([nodeid, ...])              # monitored items; their values land in conn.values
    await conn.call(object_id, method_id, 1.0)
    await conn.close()                     # no stray tasks

Contract: a background task owns the asyncua ``Client``. A loss is a closed socket (noticed by
asyncua at once), a bad subscription status, or a keep-alive probe left unanswered: a probe (a
Read of the server's state every ``probe_interval`` s) that is unanswered while nothing at all
came from the server for ``late_after`` s makes the link ``UNSURE`` (still connected: requests go
on, skills are not failed) - a probe queued behind a server's other work is no sign of a loss
while its answers still arrive. It is lost when the operating system also shows the probe's
bytes unacknowledged and retransmitted (the link is cut: on Linux, read from the socket's
TCP_INFO), or when nothing came for ``loss_window`` s (a hung server). A loaded machine answers late but its kernel acknowledges at once, so it stays unsure
and never turns lost; time in which the orchestrator's own loop was stalled is not counted.
On a loss the connection turns ``LOST``,
drops every cached value, tells its listeners, throws the client away and connects a fresh one
with exponential back-off (``backoff`` to ``max_backoff`` s). Every new connection re-reads the
namespace array (NodeIds are remapped by namespace URI, so a restarted server with another
index order still works) and re-creates one subscription holding every watched node; the caller
does nothing. ``generation`` counts connections: a leaf that started a skill on generation 3 knows
its run was lost when it reads 4. Data changes are delivered to ``on_change`` listeners
synchronously from asyncua's dispatch task; state changes to ``on_state`` listeners.
"""

from __future__ import annotations

import asyncio
import contextlib
import enum
import logging
import socket
import struct
import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from asyncua import Client, ua
from asyncua.common.subscription import DataChangeNotif, Subscription

from ..security.client import secure_client
from ..security.config import SecurityConfig

__all__ = ["Connection", "ConnectionLost", "LinkState", "subscription_parameters"]

log = logging.getLogger(__name__)

ChangeListener = Callable[[ua.NodeId, Any], None]
EventListener = Callable[[Any], None]
StateListener = Callable[["Connection", "LinkState"], None]


_REFUSALS = ("BadUserAccessDenied", "BadIdentityTokenRejected", "BadIdentityTokenInvalid", "BadCertificateUntrusted",
             "BadSecurityModeRejected", "BadSecurityPolicyRejected", "BadCertificateInvalid",
             "BadCertificateUriInvalid", "BadCertificateUseNotAllowed", "BadCertificateTimeInvalid")


_IDLE_WATCHDOG_S = 3600.0
_OPERATIONS_PER_REQUEST = 500  # nodes per Read or CreateMonitoredItems, under a server's usual 1000
_TCP_INFO_RETRANSMITS, _TCP_INFO_BACKOFF, _TCP_INFO_UNACKED = 2, 4, 24  # offsets in Linux' struct tcp_info


def _link_cut(client: Client) -> bool:
    """The kernel holds bytes we sent that the peer never acknowledged, and retransmits them.

    False where TCP_INFO cannot be read (the loss window then decides alone)."""
    protocol = getattr(client.uaclient, "protocol", None)
    transport = getattr(protocol, "transport", None)
    sock = transport.get_extra_info("socket") if transport is not None else None
    tcp_info = getattr(socket, "TCP_INFO", None)
    if sock is None or tcp_info is None:
        return False
    try:
        info = sock.getsockopt(socket.IPPROTO_TCP, tcp_info, 104)
    except OSError:
        return False
    if len(info) < _TCP_INFO_UNACKED + 4:
        return False
    unacked = struct.unpack_from("I", info, _TCP_INFO_UNACKED)[0]
    return unacked > 0 and (info[_TCP_INFO_RETRANSMITS] > 0 or info[_TCP_INFO_BACKOFF] > 0)


def _refusal(exc: BaseException) -> bool:
    """A first connection refused for who we are (identity, certificate, security), not for the network."""
    if isinstance(exc, ua.UaStatusCodeError):
        return type(exc).__name__ in _REFUSALS
    return isinstance(exc, ua.UaError) and "No matching endpoints" in str(exc)


class LinkState(enum.Enum):
    CONNECTING = "connecting"
    CONNECTED = "connected"
    UNSURE = "unsure"  # connected, but a keep-alive probe is late
    LOST = "lost"
    CLOSED = "closed"


class ConnectionLost(ConnectionError):
    """A request could not be made or answered because the server is not connected."""


def subscription_parameters(publishing_interval_ms: float = 0.0, keepalive_count: int = 200,
                            lifetime_count: int = 2400) -> ua.CreateSubscriptionParameters:
    """Explicit subscription parameters: interval 0 publishes every change at once."""
    params = ua.CreateSubscriptionParameters()
    params.RequestedPublishingInterval = publishing_interval_ms
    params.RequestedLifetimeCount = lifetime_count
    params.RequestedMaxKeepAliveCount = keepalive_count
    params.MaxNotificationsPerPublish = 0
    params.PublishingEnabled = True
    params.Priority = 0
    return params


def _condition_refresh(subscription_id: int) -> ua.CallMethodRequest:
    request = ua.CallMethodRequest()
    request.ObjectId = ua.NodeId(ua.ObjectIds.ConditionType)
    request.MethodId = ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh)
    request.InputArguments = [ua.Variant(subscription_id, ua.VariantType.UInt32)]
    return request


class _Handler:
    """asyncua subscription handler routing into the connection (sync: no awaits)."""

    def __init__(self, conn: Connection, generation: int) -> None:
        self.conn = conn
        self.generation = generation

    def datachange_notification(self, node: Any, val: Any, data: DataChangeNotif) -> None:
        if self.generation == self.conn.generation:
            self.conn._changed(node.nodeid, val)

    def event_notification(self, event: Any) -> None:
        if self.generation == self.conn.generation:
            self.conn._event(event)

    def status_change_notification(self, status: ua.StatusChangeNotification) -> None:
        if self.generation == self.conn.generation and not status.Status.is_good():
            self.conn._lost(f"subscription status {status.Status.name}")


class Connection:
    """A managed client for one endpoint; see the module docstring for the contract."""

    def __init__(
        self,
        endpoint: str,
        *,
        name: str | None = None,
        request_timeout: float = 2.0,
        probe_interval: float = 0.5,
        late_after: float = 1.0,
        loss_window: float = 30.0,
        answer_timeout: float = 60.0,
        backoff: float = 0.1,
        max_backoff: float = 2.0,
        publishing_interval_ms: float = 0.0,
        queue_size: int = 32,
        security: SecurityConfig | None = None,
    ) -> None:
        self.endpoint = endpoint
        self.security = security or SecurityConfig()
        self.name = name or endpoint
        self.request_timeout = request_timeout
        self.probe_interval = probe_interval
        self.late_after = late_after
        self.loss_window = loss_window
        #: a request waits this long for its answer while the link lives (a loss fails it sooner)
        self.answer_timeout = answer_timeout
        #: monotonic time the link turned unsure, None while probes are answered in time
        self.unsure_since: float | None = None
        self.backoff = backoff
        self.max_backoff = max_backoff
        self.publishing_interval_ms = publishing_interval_ms
        self.queue_size = queue_size
        self.state = LinkState.CONNECTING
        self.generation = 0
        self.values: dict[ua.NodeId, Any] = {}
        self.namespaces: list[str] = []
        self.last_error = ""
        self.connected_at: float | None = None
        self.client: Client | None = None
        self._watched: dict[ua.NodeId, None] = {}  # insertion-ordered set, NodeIds in the original indices
        self._remap: dict[int, int] = {}
        self._unmap: dict[int, int] = {}
        self._sub: Subscription | None = None
        self._handles: dict[ua.NodeId, int] = {}
        self._change_listeners: list[ChangeListener] = []
        self._event_listeners: list[EventListener] = []
        #: event items: notifier -> (filter, ConditionRefresh after creating it); see watch_events
        self._events: dict[ua.NodeId, tuple[ua.EventFilter, bool]] = {}
        self._state_listeners: list[StateListener] = []
        self._task: asyncio.Task[None] | None = None
        self._lost_event = asyncio.Event()
        self._connected_event = asyncio.Event()
        self._sub_lock = asyncio.Lock()
        self._pending_watch: asyncio.Task[None] | None = None
        self._keepalive_task: asyncio.Task[None] | None = None
        self._heard = 0.0  # monotonic time the server last sent anything

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def connected(self) -> bool:
        """Connected, also while unsure (a late probe is no loss)."""
        return self.state in (LinkState.CONNECTED, LinkState.UNSURE)

    async def start(self, timeout: float = 5.0) -> None:
        """Start the background task and wait for the first connection (ConnectionError on timeout)."""
        if self._task is None:
            self._task = asyncio.create_task(self._run(), name=f"opcua-skills connection {self.name}")
        try:
            await asyncio.wait_for(self._connected_event.wait(), timeout)
        except TimeoutError:
            raise ConnectionError(f"cannot connect to {self.endpoint} within {timeout:g} s: {self.last_error}") from None
        if not self.connected:
            raise ConnectionRefusedError(f"{self.endpoint} refused us: {self.last_error}")

    async def wait_connected(self, timeout: float | None = None) -> bool:
        """Wait until connected (True) or the timeout passes (False)."""
        if self.connected:
            return True
        try:
            await asyncio.wait_for(self._connected_event.wait(), timeout)
        except TimeoutError:
            return False
        return self.connected

    async def close(self) -> None:
        """Disconnect and stop reconnecting; idempotent. Leaves no task behind."""
        task, self._task = self._task, None
        self._set_state(LinkState.CLOSED)
        self._lost_event.set()
        if self._pending_watch is not None:
            self._pending_watch.cancel()
            await asyncio.gather(self._pending_watch, return_exceptions=True)
        if task is not None:
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
        await self._drop_client()

    async def __aenter__(self) -> Connection:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    # -- listeners ---------------------------------------------------------------------------

    def on_change(self, fn: ChangeListener) -> Callable[[], None]:
        """``fn(nodeid, value)`` after every data change of a watched node (and None on loss)."""
        self._change_listeners.append(fn)
        return lambda: self._change_listeners.remove(fn) if fn in self._change_listeners else None

    def on_event(self, fn: EventListener) -> Callable[[], None]:
        """``fn(event)`` for every event notification (an asyncua Event with the filter's fields)."""
        self._event_listeners.append(fn)
        return lambda: self._event_listeners.remove(fn) if fn in self._event_listeners else None

    def on_state(self, fn: StateListener) -> Callable[[], None]:
        """``fn(connection, state)`` after every change of the link state."""
        self._state_listeners.append(fn)
        return lambda: self._state_listeners.remove(fn) if fn in self._state_listeners else None

    # -- watching ----------------------------------------------------------------------------

    def watch(self, nodeids: Iterable[ua.NodeId]) -> None:
        """Add monitored items (idempotent); they are subscribed now if connected and on every reconnect."""
        new = [n for n in nodeids if n not in self._watched]
        if not new:
            return
        for n in new:
            self._watched[n] = None
        if self.connected and self._sub is not None:
            gen = self.generation
            prev = self._pending_watch

            async def add() -> None:
                if prev is not None:
                    await asyncio.gather(prev, return_exceptions=True)
                await self._subscribe(new, gen)

            self._pending_watch = asyncio.create_task(add())

    async def watch_now(self, nodeids: Iterable[ua.NodeId]) -> None:
        """Like ``watch`` but waits until the items are subscribed and their values are cached.

        The subscription's first notifications arrive on their own schedule, so the values still
        missing are read once (a notification that came meanwhile wins)."""
        nodeids = list(nodeids)
        self.watch(nodeids)
        if self._pending_watch is not None:
            await asyncio.gather(self._pending_watch, return_exceptions=True)
        missing = [n for n in dict.fromkeys(nodeids) if n not in self.values]
        if missing and self.connected:
            for nid, value in zip(missing, await self.read_many(missing), strict=True):
                if nid not in self.values and value is not None:
                    self._changed(self.to_server(nid), value)

    async def watch_events(self, notifier: ua.NodeId, evfilter: ua.EventFilter, *,
                           condition_refresh: bool = False) -> bool:
        """One event monitored item on ``notifier`` in the connection's subscription (idempotent,
        re-created on every reconnect); events go to the ``on_event`` listeners. With
        ``condition_refresh`` each creation is followed by ConditionRefresh into this subscription,
        so the retained conditions are sent again (between RefreshStart and RefreshEnd events).
        Returns whether the item exists now (and, if asked, the refresh was accepted)."""
        if notifier not in self._events:
            self._events[notifier] = (evfilter, condition_refresh)
            if self.connected and self._sub is not None:
                async with self._sub_lock:
                    return await self._subscribe_events(notifier, self.generation)
            return False
        return self.connected

    # -- requests ----------------------------------------------------------------------------

    def to_server(self, nodeid: ua.NodeId) -> ua.NodeId:
        idx = self._remap.get(nodeid.NamespaceIndex, nodeid.NamespaceIndex)
        if idx == nodeid.NamespaceIndex:
            return nodeid
        return ua.NodeId(nodeid.Identifier, idx, nodeid.NodeIdType)

    def from_server(self, nodeid: ua.NodeId) -> ua.NodeId:
        idx = self._unmap.get(nodeid.NamespaceIndex, nodeid.NamespaceIndex)
        if idx == nodeid.NamespaceIndex:
            return nodeid
        return ua.NodeId(nodeid.Identifier, idx, nodeid.NodeIdType)

    def _client(self) -> Client:
        client = self.client
        if client is None or not self.connected:
            raise ConnectionLost(f"not connected to {self.name} ({self.endpoint}): {self.last_error or 'connecting'}")
        return client

    async def call(self, object_id: ua.NodeId, method_id: ua.NodeId, *args: Any) -> list[Any]:
        """Call a method; returns its outputs. Raises ``ua.UaStatusCodeError`` for a refusal and
        ``ConnectionLost`` when the server cannot be reached."""
        client = self._client()
        request = ua.CallMethodRequest()
        request.ObjectId = self.to_server(object_id)
        request.MethodId = self.to_server(method_id)
        request.InputArguments = [a if isinstance(a, ua.Variant) else ua.Variant(a) for a in args]
        try:
            results = await client.uaclient.call([request])
        except TimeoutError:
            raise TimeoutError(f"no answer from {self.name} to a call within {self.answer_timeout:g} s") from None
        except (OSError, ConnectionError) as exc:
            raise self._transport_failed("a call", exc) from None
        result = results[0]
        result.StatusCode.check()
        return [v.Value for v in result.OutputArguments or []]

    async def read(self, nodeid: ua.NodeId, attribute: ua.AttributeIds = ua.AttributeIds.Value) -> Any:
        return (await self.read_many([nodeid], attribute))[0]

    async def read_many(self, nodeids: Sequence[ua.NodeId],
                        attribute: ua.AttributeIds = ua.AttributeIds.Value) -> list[Any]:
        """Read one attribute of many nodes in one request; a bad status reads as None."""
        client = self._client()
        results: list[ua.DataValue] = []
        for i in range(0, len(nodeids), _OPERATIONS_PER_REQUEST):
            params = ua.ReadParameters()
            for nid in nodeids[i:i + _OPERATIONS_PER_REQUEST]:
                rv = ua.ReadValueId()
                rv.NodeId = self.to_server(nid)
                rv.AttributeId = attribute
                params.NodesToRead.append(rv)
            try:
                results += await client.uaclient.read(params)
            except TimeoutError:
                raise TimeoutError(f"no answer from {self.name} to a read within {self.answer_timeout:g} s") from None
            except (OSError, ConnectionError) as exc:
                raise self._transport_failed("a read", exc) from None
        out = []
        for dv in results:
            good = dv.StatusCode is None or dv.StatusCode.is_good()
            out.append(dv.Value.Value if good and dv.Value is not None else None)
        return out

    async def write(self, nodeid: ua.NodeId, value: ua.Variant) -> None:
        """Write a value; raises ``ua.UaStatusCodeError`` for a refusal."""
        client = self._client()
        params = ua.WriteParameters()
        wv = ua.WriteValue()
        wv.NodeId = self.to_server(nodeid)
        wv.AttributeId = ua.AttributeIds.Value
        wv.Value = ua.DataValue(value)
        params.NodesToWrite.append(wv)
        try:
            results = await client.uaclient.write(params)
        except TimeoutError:
            raise TimeoutError(f"no answer from {self.name} to a write within {self.answer_timeout:g} s") from None
        except (OSError, ConnectionError) as exc:
            raise self._transport_failed("a write", exc) from None
        results[0].check()

    def _transport_failed(self, what: str, exc: BaseException) -> ConnectionLost:
        """A request failed because the socket did: the link is lost now (not when asyncua's
        supervisor gets to it), so that whoever sees the error also sees the loss."""
        reason = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        self._lost(reason)
        return ConnectionLost(f"lost connection to {self.name} during {what}: {reason}")

    # -- internals ---------------------------------------------------------------------------

    def _set_state(self, state: LinkState) -> None:
        if self.state is state:
            return
        previous, self.state = self.state, state
        if state is LinkState.UNSURE:
            self.unsure_since = time.monotonic()
        else:
            self.unsure_since = None
        if state is LinkState.CONNECTED and previous is not LinkState.UNSURE:
            self._connected_event.set()
            self.connected_at = time.monotonic()
        elif not self.connected:
            self._connected_event.clear()
        for fn in list(self._state_listeners):
            try:
                fn(self, state)
            except Exception:  # noqa: BLE001 - a listener must not break the connection
                log.exception("%s: state listener failed", self.name)

    def _changed(self, nodeid: ua.NodeId, value: Any) -> None:
        nid = self.from_server(nodeid)
        self.values[nid] = value
        for fn in self._change_listeners:
            try:
                fn(nid, value)
            except Exception:  # noqa: BLE001
                log.exception("%s: change listener failed", self.name)

    def _event(self, event: Any) -> None:
        for fn in list(self._event_listeners):
            try:
                fn(event)
            except Exception:  # noqa: BLE001
                log.exception("%s: event listener failed", self.name)

    def _lost(self, reason: str) -> None:
        if not self.connected:
            return
        log.info("%s: connection lost: %s", self.name, reason)
        self.last_error = reason
        self.values.clear()
        self._set_state(LinkState.LOST)
        self._lost_event.set()

    async def _run(self) -> None:
        delay = self.backoff
        while True:
            try:
                await self._connect_once()
                delay = self.backoff
                await self._lost_event.wait()
            except asyncio.CancelledError:
                raise
            except Exception as exc:  # noqa: BLE001 - any failure to connect is retried
                self.last_error = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
                log.debug("%s: connect failed: %s", self.name, self.last_error)
                if not self.generation and _refusal(exc):
                    plain_refused = not self.security.secure and isinstance(exc, ua.uaerrors.BadSecurityModeRejected)
                    if "No matching endpoints" in str(exc) or plain_refused:
                        self.last_error = ("the server offers no endpoint without security (connect with --secure)"
                                           if not self.security.secure else
                                           f"the server offers no {self.security.policy} {self.security.mode} endpoint")
                    self._set_state(LinkState.CLOSED)  # no retry mends a wrong password or an untrusted certificate
                    self._connected_event.set()
                    return
                if self.connected:
                    self._lost(self.last_error)
            if self.state is LinkState.CLOSED:
                return
            await self._drop_client()
            if self.state is not LinkState.LOST:
                self._set_state(LinkState.LOST if self.generation else LinkState.CONNECTING)
            await asyncio.sleep(delay)
            delay = min(delay * 2, self.max_backoff)

    async def _connect_once(self) -> None:
        self._lost_event.clear()
        # a busy server answers late: requests wait up to answer_timeout, a lost link fails them
        # sooner (the keep-alive drops the client); asyncua's own probe, which gives up after 0.5 s, is idled
        client = Client(self.endpoint, timeout=max(self.request_timeout, self.answer_timeout),
                        watchdog_intervall=_IDLE_WATCHDOG_S, auto_reconnect=False)
        client.session_timeout = 60_000
        client.name = client.description = "opcua-skills orchestrator"
        client.application_uri = "urn:opcua-skills:orchestrator"
        if self.security.secure:
            await asyncio.wait_for(secure_client(client, self.security), self.request_timeout * 2)
        self.client = client
        await asyncio.wait_for(client.connect(), self.request_timeout * 2)
        gen = self.generation + 1

        async def lost(exc: Exception) -> None:
            if self.generation == gen:
                self._lost(f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__)

        client.connection_lost_callback = lost
        protocol = client.uaclient.protocol
        received = protocol.data_received

        def heard(data: bytes) -> None:
            self._heard = time.monotonic()
            received(data)

        protocol.data_received = heard  # type: ignore[method-assign]
        namespaces = await client.get_namespace_array()
        if not self.namespaces:
            self.namespaces = list(namespaces)
        self._remap = {}
        for i, uri in enumerate(self.namespaces):
            if uri in namespaces and namespaces.index(uri) != i:
                self._remap[i] = namespaces.index(uri)
        self._unmap = {v: k for k, v in self._remap.items()}
        self.generation = gen
        self.values.clear()
        self._handles = {}
        self._sub = Subscription(client.uaclient.session, subscription_parameters(self.publishing_interval_ms),
                                 _Handler(self, gen))
        await self._sub.init()
        await self._subscribe(list(self._watched), gen)
        async with self._sub_lock:
            for notifier in list(self._events):
                await self._subscribe_events(notifier, gen)
        self.last_error = ""
        self._set_state(LinkState.CONNECTED)
        self._keepalive_task = asyncio.create_task(self._keepalive(client, gen), name=f"keep-alive {self.name}")

    async def _subscribe(self, nodeids: list[ua.NodeId], gen: int) -> None:
        if not nodeids or self._sub is None or self.client is None or gen != self.generation:
            return
        async with self._sub_lock:
            nodes = [self.client.get_node(self.to_server(n)) for n in nodeids if n not in self._handles]
            if not nodes:
                return
            for i in range(0, len(nodes), _OPERATIONS_PER_REQUEST):
                chunk = nodes[i:i + _OPERATIONS_PER_REQUEST]
                try:
                    handles = await self._sub.subscribe_data_change(chunk, queuesize=self.queue_size,
                                                                  sampling_interval=0.0)
                except (OSError, TimeoutError, ConnectionError, ua.UaError) as exc:
                    log.info("%s: subscribe failed: %s", self.name, exc)
                    return
                refused = []
                for node, handle in zip(chunk, handles, strict=True):
                    if isinstance(handle, int):
                        self._handles[self.from_server(node.nodeid)] = handle
                    else:
                        refused.append(handle)
                if refused:
                    log.warning("%s: the server refused %d of %d monitored items (%s): their values stay unknown",
                                self.name, len(refused), len(chunk), getattr(refused[0], "name", refused[0]))

    async def _subscribe_events(self, notifier: ua.NodeId, gen: int) -> bool:
        """Create the event item on ``notifier`` (holding the subscription lock); then ConditionRefresh."""
        sub, client = self._sub, self.client
        if sub is None or client is None or gen != self.generation:
            return False
        evfilter, refresh = self._events[notifier]
        try:
            await sub.subscribe_events(client.get_node(self.to_server(notifier)), evfilter=evfilter,
                                       queuesize=self.queue_size)
            if refresh and sub.subscription_id is not None:
                status = (await client.uaclient.call([_condition_refresh(sub.subscription_id)]))[0].StatusCode
                if not status.is_good():
                    log.info("%s: ConditionRefresh refused: %s", self.name, status.name)
                    return False
        except (OSError, TimeoutError, ConnectionError, ua.UaError) as exc:
            log.info("%s: events of %s not subscribed: %s", self.name, notifier.to_string(), exc)
            return False
        return True

    async def _keepalive(self, client: Client, gen: int) -> None:
        """Probe the server; turn unsure on a late answer, lost on a cut link or a long silence."""
        params = ua.ReadParameters()
        rv = ua.ReadValueId()
        rv.NodeId = ua.NodeId(ua.ObjectIds.Server_ServerStatus_State)
        rv.AttributeId = ua.AttributeIds.Value
        params.NodesToRead.append(rv)
        step = min(0.1, self.probe_interval)
        probe: asyncio.Future[Any] | None = None
        sent = answered = time.monotonic()
        try:
            while self.generation == gen and self.connected:
                now = time.monotonic()
                if probe is None and now - answered >= self.probe_interval:
                    probe, sent = asyncio.ensure_future(client.uaclient.read(params)), now
                if probe is not None and probe.done():
                    if probe.cancelled() or probe.exception() is not None:
                        exc = probe.exception() if not probe.cancelled() else None
                        if not isinstance(exc, TimeoutError):  # a timed-out probe is judged by its age below
                            self._lost(f"keep-alive failed: {type(exc).__name__}: {exc}")
                            return
                    else:
                        probe, answered = None, now
                        if self.state is LinkState.UNSURE:
                            log.info("%s: keep-alive answered again", self.name)
                            self._set_state(LinkState.CONNECTED)
                        continue
                if probe is not None:
                    age = now - max(sent, self._heard)
                    if age >= self.loss_window:
                        self._lost(f"keep-alive unanswered, nothing from the server for {age:.1f} s")
                        return
                    if age >= self.late_after:
                        if _link_cut(client):
                            self._lost(f"keep-alive unanswered, nothing from the server for {age:.1f} s and the "
                                       "link does not acknowledge (cut)")
                            return
                        if self.state is LinkState.CONNECTED:
                            log.info("%s: nothing from the server for %.1f s: unsure", self.name, age)
                            self._set_state(LinkState.UNSURE)
                before = time.monotonic()
                await asyncio.sleep(step)
                stalled = time.monotonic() - before - step
                if stalled > step:  # our own loop was busy: that time says nothing about the server
                    sent += stalled
                    answered += stalled
                    self._heard = min(self._heard + stalled, time.monotonic())
        finally:
            if probe is not None and not probe.done():
                probe.cancel()

    async def _drop_client(self) -> None:
        """Throw the client away with every task of its own; finished even when the caller is
        cancelled meanwhile (``close()`` during a reconnect), which then goes on."""
        client, self.client = self.client, None
        self._sub = None
        keepalive, self._keepalive_task = self._keepalive_task, None
        if keepalive is asyncio.current_task():
            keepalive = None
        if client is None and keepalive is None:
            return
        disposal = asyncio.ensure_future(self._dispose(client, keepalive))
        try:
            await asyncio.shield(disposal)
        except asyncio.CancelledError:
            while not disposal.done():  # bounded: a disconnect of at most 1 s, then cancellations
                with contextlib.suppress(asyncio.CancelledError):
                    await asyncio.shield(disposal)
            raise

    @staticmethod
    async def _dispose(client: Client | None, keepalive: asyncio.Task[None] | None) -> None:
        if keepalive is not None:
            keepalive.cancel()
            await asyncio.gather(keepalive, return_exceptions=True)
        if client is None:
            return
        client.connection_lost_callback = None
        with contextlib.suppress(Exception):
            await asyncio.wait_for(client.disconnect(), 1.0)
        # make sure asyncua's own tasks are gone even when disconnect gave up half-way
        for name in ("_supervisor_task", "_stale_watchdog_task", "_renew_channel_task"):
            task = getattr(client, name, None)
            if isinstance(task, asyncio.Task) and not task.done():
                task.cancel()
                await asyncio.gather(task, return_exceptions=True)
        session = getattr(client.uaclient, "session", None)
        ptask = getattr(session, "_publish_task", None)
        if isinstance(ptask, asyncio.Task) and not ptask.done():
            ptask.cancel()
            await asyncio.gather(ptask, return_exceptions=True)
        with contextlib.suppress(Exception):
            client.disconnect_socket()
