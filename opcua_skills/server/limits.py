"""Transport limits of a device server: what one peer may make the server hold (README: Secure mode).

asyncua's defaults accept 100 MiB messages of 1601 chunks, 1000 connections and buffer a chunk of
any declared size (up to 4 GiB) before checking it, all before any session exists (asyncua issues
#1962/#1963: memory exhaustion through chunked FindServers/GetEndpoints requests). ``ServerLimits``
states tighter bounds and ``apply_limits`` installs them on an asyncua ``Server``:

- ``max_chunk_size`` 65535 B: the receive and send buffer; a chunk header declaring more is
  answered with ``BadTcpMessageTooLarge`` and the connection closed at once, before its body is
  buffered (asyncua reads the whole declared body first).
- ``max_message_size`` 4 MiB and ``max_chunk_count`` 66: a message being reassembled is dropped,
  with ``BadRequestTooLarge`` and a closed connection, as soon as it passes either.
- ``max_connections`` 64, ``max_connections_per_peer`` 16: connections are counted per address
  (``peer_host``: the IP address, not the port; an IPv6 address by its /64 network, which one host
  is given whole). A connection from an address that already holds ``max_connections_per_peer`` is
  answered ``BadMaxConnectionsReached`` and closed at accept, so one host's flood leaves room for
  others (a gateway or NAT in front of many clients needs a higher figure). When the server holds
  ``max_connections``, a newcomer takes the place of the oldest connection without an activated
  session of the address that holds the most of those that hold at least two more than the
  newcomer's: that connection is answered ``BadMaxConnectionsReached`` and closed. So a few
  addresses at their cap cannot lock others out, and only an address above its share loses a
  connection; an activated session is never closed to make room (in secure mode that needs a
  trusted certificate and a user, and a user holds at most ``max_sessions_per_user``). Otherwise
  the newcomer is refused the same way.
- ``max_key_operations_per_peer`` 20 a second (40 at once) and ``max_key_operations`` 100 a second
  (200 at once) for all peers together: the private-key operations peers may make the server do -
  each OPN of a secure channel (asyncua decrypts it with the server's RSA key) and each
  CreateSession on a secure channel (the server signs the client's nonce). Past either, the OPN is
  answered ``BadTcpServerTooBusy`` and the connection closed, the CreateSession
  ``BadTcpServerTooBusy``; the budgets refill with time. A client needs two to connect, so a
  trusted peer that loops reconnecting costs the server a bounded share of a core, and so do
  many addresses together (the sessions already open keep their share of the CPU).
- ``max_pending_messages`` 128 chunks queued per connection (at most 8 MiB) behind the processor.
- ``activation_timeout_s`` 10 s: a connection that has had no activated session for that long is
  closed: one that never sends HEL, one that stops after HEL, OPN or CreateSession, and one whose
  session was closed or moved away (asyncua checks once, 10 s after accept, and never again), so a
  half-sent discovery request or an idle socket is not held for long.
- ``max_send_backlog`` 4 MiB: responses queued for a client that does not read them. Past it the
  server reads no more requests from that connection until the client has taken its answers
  (asyncua writes without limit); the requests it then keeps sending fill ``max_pending_messages``
  and the connection is closed.

Worst case held by peers is about ``max_connections * (max_message_size + max_pending_messages *
max_chunk_size + max_send_backlog + one response)``; the transport-limit test measures the real figure under a flood. Values from
clients are bounded separately (``values.MAX_STRING`` characters per string).

Quotas per client (enforced by ``server/sessions.py``), so that no one client exhausts what others
need; a "user" is a named user in secure mode, and each connection counts as its own anonymous user
in open mode. The global caps are set above what every connection at its quota would hold:

- ``max_sessions_per_connection`` 2, ``max_sessions_per_user`` 16 (``BadTooManySessions``); a
  session not activated within ``activation_timeout_s`` is closed, and every session of a
  connection that closes is freed unless it is activated, has subscriptions and may still move to
  a new secure channel (secure mode only), which it may do until its timeout;
- ``max_session_creations_per_connection`` 8: CreateSession calls one connection may make in its
  life (``BadTooManySessions`` after), so that a client cannot loop CreateSession - abandoning the
  one it never activates - and make the server sign a nonce for each (an RSA operation in secure
  mode); a client that needs more sessions opens another connection;
- ``max_session_timeout_s`` 60: what a client asks for is revised down to it;
- ``max_subscriptions_per_session`` 8, ``max_subscriptions_per_user`` 32
  (``BadTooManySubscriptions``);
- ``max_monitored_items_per_session`` 2000 and ``max_monitored_items_per_node`` 4 (one session
  watching one attribute of one node; a client needs one), and ``max_event_items_per_user`` 16
  (every event is offered to each event item on its notifiers, which evaluates its filter and
  selects its fields: up to 0.8 ms an item at the filter limits of ``server/eventfilter.py``; as
  many as the sessions a user may hold, so a client that reconnects with one event item in each
  session, its old ones waiting out their timeout, meets the session quota first),
  each refused item ``BadTooManyMonitoredItems``; ``max_queue_size`` 100: a larger queue is revised down to it;
- ``max_retained_messages`` 100 per subscription: notifications sent but not acknowledged, kept
  for Republish; past it the oldest is dropped (asyncua keeps 5000, each as large as a Publish
  answer, for a client that never acknowledges);
- ``max_operations_per_request`` 1000 nodes per Read, Write, Call, Browse,
  TranslateBrowsePathsToNodeIds or CreateMonitoredItems (``BadTooManyOperations``), handled in
  slices of ``operations_per_slice`` with the event loop free in between, so a long request does
  not stall the other clients.
"""

from __future__ import annotations

import asyncio
import ipaddress
import logging
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from asyncua import Server, ua
from asyncua.common.connection import TransportLimits
from asyncua.ua.ua_binary import uatcp_to_binary

__all__ = ["DEFAULT_LIMITS", "KeyOperationBudget", "ServerLimits", "add_connection_hook", "apply_limits", "peer_host", "refuse_transport"]

log = logging.getLogger(__name__)

_HEADER_SIZE = 8  # MessageType (3), ChunkType (1), MessageSize (UInt32, little-endian)


@dataclass(frozen=True)
class ServerLimits:
    """Bounds on what clients may make a server hold; see the module docstring for the defaults."""

    max_chunk_size: int = 65535
    max_message_size: int = 4 * 1024 * 1024
    max_chunk_count: int = 66  # ceil(4 MiB / 65535) + 1: a full-size message in full-size chunks
    max_connections: int = 64
    max_connections_per_peer: int = 16
    max_key_operations_per_peer: float = 20.0
    max_key_operations: float = 100.0
    max_send_backlog: int = 4 * 1024 * 1024
    max_pending_messages: int = 128
    activation_timeout_s: float = 10.0
    max_sessions_per_connection: int = 2
    max_session_creations_per_connection: int = 8
    max_sessions_per_user: int = 16
    max_session_timeout_s: float = 60.0
    max_subscriptions_per_session: int = 8
    max_subscriptions_per_user: int = 32
    max_monitored_items_per_session: int = 2000
    max_monitored_items_per_node: int = 4
    max_event_items_per_user: int = 16
    max_queue_size: int = 100
    max_retained_messages: int = 100
    max_operations_per_request: int = 1000
    max_nodes_per_browse: int = 250
    slice_s: float = 0.005

    def __post_init__(self) -> None:
        if self.max_chunk_size < 8192:
            raise ValueError("max_chunk_size must be at least 8192 (OPC UA Part 6)")
        for name in ("max_message_size", "max_chunk_count", "max_connections", "max_connections_per_peer",
                     "max_key_operations_per_peer", "max_key_operations", "max_send_backlog", "max_pending_messages",
                     "max_sessions_per_connection", "max_session_creations_per_connection", "max_sessions_per_user", "max_subscriptions_per_session",
                     "max_subscriptions_per_user", "max_monitored_items_per_session",
                     "max_monitored_items_per_node", "max_event_items_per_user", "max_queue_size", "max_retained_messages", "max_operations_per_request",
                     "max_nodes_per_browse"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive (0 would mean unlimited in asyncua)")
        for name in ("activation_timeout_s", "max_session_timeout_s", "slice_s"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive")

    @property
    def max_sessions(self) -> int:
        """The server-wide session cap: every connection at its quota fits under it."""
        return self.max_connections * self.max_sessions_per_connection

    @property
    def max_subscriptions(self) -> int:
        """The server-wide subscription cap: every session at its quota fits under it."""
        return self.max_sessions * self.max_subscriptions_per_session

    def transport_limits(self) -> TransportLimits:
        return TransportLimits(max_recv_buffer=self.max_chunk_size, max_send_buffer=self.max_chunk_size,
                               max_chunk_count=self.max_chunk_count, max_message_size=self.max_message_size)


DEFAULT_LIMITS = ServerLimits()


def apply_limits(server: Server, limits: ServerLimits = DEFAULT_LIMITS) -> None:
    """Install ``limits`` on ``server`` (before ``server.start()``)."""
    server.limits = limits.transport_limits()
    iserver = server.iserver
    iserver.max_connections = 2 * limits.max_connections  # a backstop: ``_cap_connections`` refuses and makes room
    iserver.max_pending_messages_per_connection = limits.max_pending_messages
    iserver.max_pending_activation_seconds = 0  # asyncua's one-shot check; ``_watch_idle`` replaces it
    iserver.max_session_timeout_ms = limits.max_session_timeout_s * 1000
    iserver.min_session_timeout_ms = min(iserver.min_session_timeout_ms, iserver.max_session_timeout_ms)
    iserver.max_subscriptions = limits.max_subscriptions
    iserver.max_monitored_item_queue_size = limits.max_queue_size
    iserver.max_unacked_messages_per_subscription = limits.max_retained_messages
    add_connection_hook(server, lambda protocol: _cap_connections(protocol, limits.max_connections,
                                                                  limits.max_connections_per_peer))
    add_connection_hook(server, lambda protocol: _guard_chunk_size(protocol, limits.max_chunk_size))
    add_connection_hook(server, lambda protocol: _bound_send_backlog(protocol, limits.max_send_backlog))
    add_connection_hook(server, lambda protocol: _watch_idle(protocol, limits.activation_timeout_s))


ConnectionHook = Callable[[Any], None]


def add_connection_hook(server: Server, hook: ConnectionHook) -> None:
    """Call ``hook(protocol)`` for every accepted connection, before its first byte is processed.

    asyncua has no such hook: its listening socket builds each connection's protocol and appends it
    to ``bserver.clients`` (read at every accept) just before starting its receive loop, so a list
    that runs the hooks in ``append`` reaches every connection. Hooks run in the order added.
    """
    hooks: list[ConnectionHook] | None = getattr(server, "_opcua_skills_connection_hooks", None)
    if hooks is not None:
        hooks.append(hook)
        return
    hooks = [hook]
    server._opcua_skills_connection_hooks = hooks  # type: ignore[attr-defined]
    original_start = server.start

    async def start() -> None:
        await original_start()
        bserver = server.bserver
        bserver.clients = _HookedClients(bserver.clients, hooks)

    server.start = start  # type: ignore[method-assign]


class _HookedClients(list[Any]):
    """asyncua's list of live connections; each protocol appended is handed to the hooks first."""

    def __init__(self, items: list[Any], hooks: list[ConnectionHook]) -> None:
        super().__init__(items)
        self.hooks = hooks

    def append(self, protocol: Any) -> None:
        for hook in self.hooks:
            hook(protocol)
        super().append(protocol)


def _guard_chunk_size(protocol: Any, limit: int) -> None:
    """Close the connection as soon as a chunk header declares more than ``limit`` bytes."""
    received: Callable[[bytes], None] = protocol.data_received

    def data_received(data: bytes) -> None:
        received(data)
        pending: bytes = protocol._buffer  # what asyncua keeps: an incomplete chunk, header first
        if len(pending) < _HEADER_SIZE:
            return
        size = int.from_bytes(pending[4:8], "little")
        if size <= limit:
            return
        protocol._buffer = b""
        transport = protocol.transport
        log.warning("closing connection from %s: chunk of %d bytes declared, limit %d",
                    protocol.peer_name, size, limit)
        if transport is not None and not transport.is_closing():
            error = ua.ErrorMessage(ua.StatusCode(ua.StatusCodes.BadTcpMessageTooLarge),
                                    f"chunk of {size} bytes exceeds {limit}")
            transport.write(uatcp_to_binary(ua.MessageType.Error, error))
            transport.close()

    protocol.data_received = data_received


def _refuse(protocol: Any, code: int, reason: str) -> None:
    """Answer ``protocol``'s peer with an ERR message and close the connection."""
    refuse_transport(protocol.transport, code, reason)


def refuse_transport(transport: Any, code: int, reason: str) -> None:
    """Answer the peer of ``transport`` with an ERR message of ``code`` and close it."""
    if transport is not None and not transport.is_closing():
        transport.write(uatcp_to_binary(ua.MessageType.Error, ua.ErrorMessage(ua.StatusCode(code), reason)))
        transport.close()


def peer_host(peer_name: Any) -> Any:
    """The address a peer's connections are counted under (``peer_name`` is the transport's
    ``(host, port, ...)``): its IP address; an IPv6 one by its /64 network, an IPv4-mapped one as
    IPv4, so that a host cannot multiply its allowance with the addresses of its own network."""
    host = peer_name[0] if isinstance(peer_name, tuple) and peer_name else peer_name
    if not isinstance(host, str) or ":" not in host:
        return host
    try:
        address = ipaddress.IPv6Address(host.split("%", 1)[0])
    except ValueError:
        return host
    if address.ipv4_mapped is not None:
        return str(address.ipv4_mapped)
    return str(ipaddress.IPv6Network((address, 64), strict=False))


class KeyOperationBudget:
    """The private-key operations peers may still make a server do: a token bucket per address
    (``rate`` a second, at most ``2 * rate`` at once; ``max_key_operations_per_peer``) and one for
    all of them (``total_rate``; ``max_key_operations``)."""

    _KEPT = 1024  # addresses kept; past it, the ones whose budget is full again are forgotten

    def __init__(self, rate: float, total_rate: float = float("inf")) -> None:
        self.rate = rate
        self.total_rate = total_rate
        self._left: dict[Any, tuple[float, float]] = {}  # address -> (operations left, when counted)
        self._total = (2 * total_rate, time.monotonic())

    def take(self, host: Any) -> bool:
        """Spend one operation of ``host``'s budget and of the total; False (nothing spent) if
        either has none left."""
        now = time.monotonic()
        left = _refilled(self._left.get(host), now, self.rate)
        total = _refilled(self._total, now, self.total_rate)
        if left < 1 or total < 1:
            if host in self._left:  # a new address refused for the total is not kept: nothing was spent
                self._left[host] = (left, now)
            self._total = (total, now)
            return False
        if len(self._left) >= self._KEPT and host not in self._left:
            self._left = {h: (n, t) for h, (n, t) in self._left.items() if _refilled((n, t), now, self.rate) < 2 * self.rate}
        self._left[host], self._total = (left - 1, now), (total - 1, now)
        return True


def _refilled(bucket: tuple[float, float] | None, now: float, rate: float) -> float:
    """A token bucket's operations at ``now`` (full, ``2 * rate``, if it was never counted)."""
    most = 2 * rate
    if bucket is None:
        return most
    left, at = bucket
    return min(most, left + (now - at) * rate)


def _cap_connections(protocol: Any, total: int, per_peer: int) -> None:
    """Refuse a connection from an address that holds ``per_peer`` live connections; at ``total``,
    make room by closing one of the address that holds the most, or refuse (module docstring)."""
    host = peer_host(protocol.peer_name)
    live = [p for p in protocol.clients if p.transport is not None and not p.transport.is_closing()]
    held = Counter(peer_host(p.peer_name) for p in live)
    if held[host] >= per_peer:
        log.warning("refusing connection from %s: %d connections from that address already, limit %d",
                    protocol.peer_name, held[host], per_peer)
        _refuse(protocol, ua.StatusCodes.BadMaxConnectionsReached, f"at most {per_peer} connections per address")
        return
    if len(live) < total:
        return
    idle = [p for p in live if not _activated(p.processor)]  # the oldest first
    spare = Counter(peer_host(p.peer_name) for p in idle)
    room = [a for a in spare if held[a] >= held[host] + 2]
    if not room:
        log.warning("refusing connection from %s: %d connections held, limit %d", protocol.peer_name, len(live), total)
        _refuse(protocol, ua.StatusCodes.BadMaxConnectionsReached, f"the server holds its {total} connections")
        return
    top = max(room, key=lambda a: held[a])
    victim = next(p for p in idle if peer_host(p.peer_name) == top)
    log.warning("closing a connection from %s (its address holds %d) to make room for %s", victim.peer_name,
                held[top], protocol.peer_name)
    _refuse(victim, ua.StatusCodes.BadMaxConnectionsReached, "closed to make room for another address")


def _activated(processor: Any) -> bool:
    """Does the connection hold an activated session (any of ``SkillProcessor.sessions``)?"""
    sessions = getattr(processor, "sessions", None)
    if isinstance(sessions, dict):
        return any(s.is_activated() for s in sessions.values())
    session = getattr(processor, "session", None)
    return session is not None and bool(session.is_activated())


def _watch_idle(protocol: Any, timeout: float) -> None:
    """Close the connection once it has been without an activated session for ``timeout`` seconds."""
    transport = protocol.transport
    if transport is None or transport.is_closing():
        return

    async def watch() -> None:
        loop = asyncio.get_running_loop()
        since = loop.time()
        while not transport.is_closing():
            await asyncio.sleep(min(1.0, timeout / 4))
            if _activated(protocol.processor):
                since = loop.time()
            elif loop.time() - since >= timeout:
                log.warning("closing connection from %s: no activated session for %.1f s", protocol.peer_name,
                            timeout)
                _refuse(protocol, ua.StatusCodes.BadTimeout, f"no activated session within {timeout} s")
                return

    task = asyncio.get_running_loop().create_task(watch())
    _tasks.add(task)
    task.add_done_callback(_tasks.discard)


_tasks: set[asyncio.Task[None]] = set()  # the idle watchers, referenced until they end


def _bound_send_backlog(protocol: Any, limit: int) -> None:
    """Stop taking requests from a peer while more than ``limit`` bytes of its answers wait unsent.

    asyncio tells a protocol when its transport's buffer passes the high-water mark
    (``pause_writing``) and when it has drained (``resume_writing``); asyncua ignores both and keeps
    writing. Here the connection's message loop waits before each request while paused.
    """
    transport = protocol.transport
    if transport is None or transport.is_closing():
        return
    transport.set_write_buffer_limits(high=limit)
    writable = asyncio.Event()
    writable.set()
    protocol.pause_writing = writable.clear
    protocol.resume_writing = writable.set
    process_one: Callable[[Any, Any], Any] = protocol._process_one_msg

    async def process_when_writable(header: Any, buf: Any) -> bool:
        if not writable.is_set():
            log.info("connection from %s: %d bytes of answers unread; waiting", protocol.peer_name,
                     transport.get_write_buffer_size())
            await writable.wait()
        return bool(await process_one(header, buf))

    protocol._process_one_msg = process_when_writable
