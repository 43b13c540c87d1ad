"""Transport limits of a device server: what one peer may make the server hold (DESIGN section 10).

asyncua's defaults accept 100 MiB messages of 1601 chunks, 1000 connections and buffer a chunk of
any declared size (up to 4 GiB) before checking it, all before any session exists (asyncua issues
#1962/#1963: memory exhaustion through chunked FindServers/GetEndpoints requests). ``ServerLimits``
states tighter bounds and ``apply_limits`` installs them on an asyncua ``Server``:

- ``max_chunk_size`` 65535 B: the receive and send buffer; a chunk header declaring more is
  answered with ``BadTcpMessageTooLarge`` and the connection closed at once, before its body is
  buffered (asyncua reads the whole declared body first).
- ``max_message_size`` 4 MiB and ``max_chunk_count`` 66: a message being reassembled is dropped,
  with ``BadRequestTooLarge`` and a closed connection, as soon as it passes either.
- ``max_connections`` 64: a connection beyond it is closed at accept.
- ``max_pending_messages`` 128 chunks queued per connection (at most 8 MiB) behind the processor.
- ``activation_timeout_s`` 10 s: a connection without an activated session is closed then, so a
  half-sent discovery request is not held for long.

Worst case held by peers is about ``max_connections * (max_message_size + max_pending_messages *
max_chunk_size)``; the transport-limit test measures the real figure under a flood. Values from
clients are bounded separately (``values.MAX_STRING`` characters per string).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from asyncua import Server, ua
from asyncua.common.connection import TransportLimits
from asyncua.ua.ua_binary import uatcp_to_binary

__all__ = ["DEFAULT_LIMITS", "ServerLimits", "apply_limits"]

log = logging.getLogger(__name__)

_HEADER_SIZE = 8  # MessageType (3), ChunkType (1), MessageSize (UInt32, little-endian)


@dataclass(frozen=True)
class ServerLimits:
    """Bounds on what clients may make a server hold; see the module docstring for the defaults."""

    max_chunk_size: int = 65535
    max_message_size: int = 4 * 1024 * 1024
    max_chunk_count: int = 66  # ceil(4 MiB / 65535) + 1: a full-size message in full-size chunks
    max_connections: int = 64
    max_pending_messages: int = 128
    activation_timeout_s: float = 10.0

    def __post_init__(self) -> None:
        if self.max_chunk_size < 8192:
            raise ValueError("max_chunk_size must be at least 8192 (OPC UA Part 6)")
        for name in ("max_message_size", "max_chunk_count", "max_connections", "max_pending_messages"):
            if getattr(self, name) <= 0:
                raise ValueError(f"{name} must be positive (0 would mean unlimited in asyncua)")
        if self.activation_timeout_s <= 0:
            raise ValueError("activation_timeout_s must be positive")

    def transport_limits(self) -> TransportLimits:
        return TransportLimits(max_recv_buffer=self.max_chunk_size, max_send_buffer=self.max_chunk_size,
                               max_chunk_count=self.max_chunk_count, max_message_size=self.max_message_size)


DEFAULT_LIMITS = ServerLimits()


def apply_limits(server: Server, limits: ServerLimits = DEFAULT_LIMITS) -> None:
    """Install ``limits`` on ``server`` (before ``server.start()``)."""
    server.limits = limits.transport_limits()
    iserver = server.iserver
    iserver.max_connections = limits.max_connections
    iserver.max_pending_messages_per_connection = limits.max_pending_messages
    iserver.max_pending_activation_seconds = limits.activation_timeout_s
    original_start = server.start

    async def start() -> None:
        await original_start()
        # The listening socket builds each connection's protocol from ``bserver.clients`` (read at
        # every accept); a list that guards each protocol as asyncua registers it reaches them all.
        bserver = server.bserver
        bserver.clients = _GuardedClients(bserver.clients, limits.max_chunk_size)

    server.start = start  # type: ignore[method-assign]


class _GuardedClients(list[Any]):
    """asyncua's list of live connections; each protocol appended gets the chunk-size guard."""

    def __init__(self, items: list[Any], max_chunk_size: int) -> None:
        super().__init__(items)
        self.max_chunk_size = max_chunk_size

    def append(self, protocol: Any) -> None:
        protocol.data_received = _guard_chunk_size(protocol, protocol.data_received, self.max_chunk_size)
        super().append(protocol)


def _guard_chunk_size(protocol: Any, received: Callable[[bytes], None], limit: int) -> Callable[[bytes], None]:
    """Close the connection as soon as a chunk header declares more than ``limit`` bytes."""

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

    return data_received
