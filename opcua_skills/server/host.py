"""One asyncua server that carries one or more devices (docs/wire-contract.md).

The host loads our type model from NodeSet2 XML, binds to 127.0.0.1 unless told otherwise, and
routes client writes through per-node guards: asyncua itself checks neither ranges nor skill
states on a write, so ``guard_writes`` replaces the write service's entry point with one that
asks the node's guard first and answers with the guard's status code; only Value attributes are
writable from the wire, and only where a node's AccessLevel says so. Sessions are bound to their
connection, with quotas per client (``sessions.py``, ``channels.py``); open mode has anonymous
clients only (asyncua's default user manager, which makes ``admin`` an Admin, is replaced). In secure mode
(``security=SecurityConfig(secure=True)``) the host offers only signed and encrypted endpoints,
and its ``authorizer`` checks the caller's role on every call and write (README: Secure mode).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import socket
from collections.abc import Awaitable, Callable
from dataclasses import replace
from typing import Any

from asyncua import Server, ua
from asyncua.crypto.permission_rules import User, UserRole

from ..security.config import SecurityConfig
from ..security.server import Authorizer, acting_as, secure_server
from .channels import bind_sessions
from .eventfilter import install_event_filters
from .limits import DEFAULT_LIMITS, ServerLimits, apply_limits
from .nodestore import slim_node_store
from .refcache import cache_reference_subtypes
from .sessions import AnonymousUsers, SessionPolicy
from .typemodel import load_type_model

__all__ = ["PortReservation", "ServerHost", "WriteGuard", "free_port"]

log = logging.getLogger(__name__)

WriteGuard = Callable[[ua.Variant, User], Awaitable[ua.StatusCode]]


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port the OS considers free right now (for servers that need a port before binding).
    Another process may be given it before it is bound; a server of ours takes a PortReservation."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class PortReservation:
    """A port the OS picked, held for a server that listens on it later (its URL names the port
    before it binds): bound with SO_REUSEADDR and not listening, so that no other process on the
    machine is given it meanwhile, while the server's own listening socket may still bind it.
    ``release()`` once the server listens (or gives up)."""

    def __init__(self, host: str = "127.0.0.1") -> None:
        self._sock: socket.socket | None = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._sock.bind((host, 0))
        self.port = int(self._sock.getsockname()[1])

    def release(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def _internal(user: User | None) -> bool:
    """The server's own session (asyncua's Admin); no client session is an Admin (``sessions.py``)."""
    return user is None or user.role is UserRole.Admin


def _writable(aspace: Any, item: ua.WriteValue) -> bool:
    """Whether the node's AccessLevel lets a client write its Value (other attributes: never)."""
    if item.AttributeId != ua.AttributeIds.Value:
        return False
    level = aspace.read_attribute_value(item.NodeId, ua.AttributeIds.AccessLevel).Value
    return level is not None and bool(int(level.Value or 0) & ua.AccessLevel.CurrentWrite.mask)


class ServerHost:
    """An asyncua server for our devices: type model loaded, writes guarded, started on demand."""

    def __init__(self, name: str, host: str = "127.0.0.1", port: int = 0,
                 security: SecurityConfig | None = None, limits: ServerLimits = DEFAULT_LIMITS) -> None:
        self.name = name
        self.security = security or SecurityConfig()
        self.authorizer = Authorizer()
        self.limits = limits  # transport limits, connection cap and quotas (server/limits.py)
        self.sessions = SessionPolicy(limits, self.authorizer)
        self.host = host
        self.port = port  # 0: chosen in init(), just before binding (not when many hosts are built)
        self.server = Server()
        self.types_idx = 0
        self.guards: dict[ua.NodeId, WriteGuard] = {}
        self.devices: list[Any] = []  # every device built on this server
        self.serving: list[Any] = []  # those started and not stopped: they set the monitored-item quota
        self._initialized = False
        self._started = False
        self._reservation: PortReservation | None = None  # port 0: held from init() until the server listens

    @property
    def endpoint(self) -> str:
        """The server's URL; an OS-chosen port is known once ``init()`` (or ``start()``) has run."""
        return f"opc.tcp://{self.host}:{self.port}/"

    @property
    def application_uri(self) -> str:
        return f"urn:opcua-skills:{self.name}"

    async def init(self) -> None:
        """Initialise the address space and load the type model (idempotent)."""
        if self._initialized:
            return
        self._initialized = True
        if not self.port:
            self._reservation = PortReservation(self.host)
            self.port = self._reservation.port
        slim_node_store()  # before the standard address space is built
        install_event_filters()
        await self.server.init()
        cache_reference_subtypes(self.server)
        apply_limits(self.server, self.limits)
        self.server.set_endpoint(self.endpoint)
        self.server.set_server_name(f"opcua-skills {self.name}")
        await self.server.set_application_uri(self.application_uri)
        if self.security.secure:
            self.sessions.trust = await secure_server(self.server, self.name, self.application_uri,
                                                      self.security, self.authorizer)
        else:
            self.server.set_security_policy([ua.SecurityPolicyType.NoSecurity])
            self.server.set_identity_tokens([ua.AnonymousIdentityToken])
            self.server.iserver.set_user_manager(AnonymousUsers())
        bind_sessions(self.server, self.sessions)
        self.types_idx = await load_type_model(self.server)
        self._guard_writes()

    def _guard_writes(self) -> None:
        service = self.server.iserver.attribute_service
        original = service.write
        aspace = self.server.iserver.aspace

        async def write(params: ua.WriteParameters, user: User | None = None) -> list[ua.StatusCode]:
            results: list[ua.StatusCode] = []
            for item in params.NodesToWrite:
                guard = self.guards.get(item.NodeId) if item.AttributeId == ua.AttributeIds.Value else None
                if item.AttributeId != ua.AttributeIds.Value and not _internal(user) and item.NodeId in aspace:
                    results.append(ua.StatusCode(ua.StatusCodes.BadNotWritable))  # no model editing
                elif not self.authorizer.may_write(user, item.NodeId):
                    results.append(ua.StatusCode(ua.StatusCodes.BadUserAccessDenied))
                elif item.NodeId not in aspace:
                    results.append(ua.StatusCode(ua.StatusCodes.BadNodeIdUnknown))
                elif guard is None:
                    one = ua.WriteParameters()
                    one.NodesToWrite = [item]
                    status = (await original(one, user if user is not None else User()))[0]
                    if status.value == ua.StatusCodes.BadUserAccessDenied and not _writable(aspace, item):
                        status = ua.StatusCode(ua.StatusCodes.BadNotWritable)  # asyncua's code for it
                    results.append(status)
                elif item.Value is None or item.Value.Value is None:
                    results.append(ua.StatusCode(ua.StatusCodes.BadTypeMismatch))
                else:
                    with acting_as(user):
                        results.append(await guard(item.Value.Value, user if user is not None else User()))
            return results

        service.write = write  # type: ignore[method-assign]

    async def start(self) -> None:
        await self.init()
        if not self._started:
            try:
                await self.server.start()
            finally:
                self._release_port()
            self._started = True
            if self.host not in ("127.0.0.1", "localhost", "::1") and not self.security.secure:
                log.warning("serving %s without security on %s: use --secure on a plant network",
                            self.name, self.endpoint)

    def serve(self, device: Any) -> None:
        """``device`` is started: it counts for the monitored-item quota (idempotent)."""
        if device not in self.serving:
            self.serving.append(device)
            self._set_item_quota()

    def withdraw(self, device: Any) -> None:
        """``device`` is stopped: it no longer counts for the monitored-item quota (idempotent)."""
        if device in self.serving:
            self.serving.remove(device)
            self._set_item_quota()

    def _set_item_quota(self) -> None:
        """A session's monitored-item quota is per device served, as if each had its own server."""
        self.sessions.limits = replace(self.limits, max_monitored_items_per_session=(
            self.limits.max_monitored_items_per_session * max(1, len(self.serving))))

    def _release_port(self) -> None:
        if self._reservation is not None:
            self._reservation.release()
            self._reservation = None

    async def stop(self) -> None:
        self._release_port()
        if self._started:
            self._started = False
            await self._stop_clock()
            await self.server.stop()

    async def _stop_clock(self) -> None:
        """End asyncua's CurrentTime loop now: its own stop waits for the loop's next turn, up to 1 s."""
        iserver = self.server.iserver
        task = iserver.time_task
        if task is not None:
            iserver._time_task_stop = True
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
            iserver.time_task = None
