"""Discovery: a local discovery server (LDS), device registration, and FindServers.

- ``DiscoveryServer`` is an asyncua Server that answers RegisterServer and FindServers (asyncua
  servers do both), with the device servers' transport limits, sessions and quotas (it alone takes
  registrations); ``opcua-skills discovery`` runs one. It forgets a server whose registration was
  not renewed within ``expiry`` seconds (default 90: three missed renewals of 30 s; OPC UA Part 12
  servers re-register periodically), so an entry does not outlive its server.
- ``register_forever(device, url)`` registers a running DeviceServer with it and renews the
  registration every ``period`` seconds until cancelled (then unregisters, best effort); an LDS
  that is not up yet is retried.
- ``find_endpoints(url)`` asks the LDS and returns the endpoint URLs of the opcua-skills device
  servers registered there (``urn:opcua-skills:*`` application URIs), the orchestrator's input.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from typing import Any

from asyncua import Client, Server, ua

__all__ = ["DiscoveryServer", "find_endpoints", "find_servers", "register_forever"]

log = logging.getLogger(__name__)

APP_PREFIX = "urn:opcua-skills:"
LDS_URI = "urn:opcua-skills:discovery"


class DiscoveryServer:
    """An LDS on ``opc.tcp://host:port/`` (port 0: a free one). Async context manager."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, expiry: float = 90.0) -> None:
        from ..server.host import PortReservation

        self.host = host
        self._reservation = None if port else PortReservation(host)  # held until the server listens
        self.port = self._reservation.port if self._reservation is not None else port
        self.expiry = expiry
        self.server = Server()
        self._renewed: dict[str, float] = {}  # application URI -> monotonic time of its last registration

    @property
    def endpoint(self) -> str:
        return f"opc.tcp://{self.host}:{self.port}/"

    async def start(self) -> None:
        from ..security.server import Authorizer
        from ..server.channels import bind_sessions
        from ..server.limits import DEFAULT_LIMITS, apply_limits
        from ..server.sessions import AnonymousUsers, SessionPolicy

        await self.server.init()
        apply_limits(self.server, DEFAULT_LIMITS)
        self.server.set_endpoint(self.endpoint)
        self.server.set_server_name("opcua-skills discovery")
        await self.server.set_application_uri(LDS_URI)
        self.server.set_security_policy([ua.SecurityPolicyType.NoSecurity])
        self.server.set_identity_tokens([ua.AnonymousIdentityToken])
        self.server.iserver.set_user_manager(AnonymousUsers())  # asyncua's default makes "admin" an Admin
        sessions = SessionPolicy(DEFAULT_LIMITS, Authorizer())
        sessions.accept_registrations = True
        bind_sessions(self.server, sessions)
        self._expire_registrations()
        try:
            await self.server.start()
        finally:
            self._release_port()

    def _release_port(self) -> None:
        if self._reservation is not None:
            self._reservation.release()
            self._reservation = None

    def _expire_registrations(self) -> None:
        iserver = self.server.iserver
        register, find = iserver.register_server, iserver.find_servers

        def registered(server: Any, conf: Any = None) -> None:
            self._renewed[server.ServerUri] = time.monotonic()
            register(server, conf)

        def fresh(*args: Any, **kw: Any) -> list[ua.ApplicationDescription]:
            self.forget_stale()
            return find(*args, **kw)

        iserver.register_server = registered  # type: ignore[method-assign]
        iserver.find_servers = fresh  # type: ignore[method-assign]

    def forget_stale(self) -> list[str]:
        """Drop the servers that did not renew within ``expiry`` s; returns their URIs."""
        now = time.monotonic()
        stale = [uri for uri, t in self._renewed.items() if now - t > self.expiry]
        for uri in stale:
            del self._renewed[uri]
            self.server.iserver._known_servers.pop(uri, None)
            log.info("forgot %s: no renewal within %g s", uri, self.expiry)
        return stale

    async def stop(self) -> None:
        self._release_port()
        await self.server.stop()

    def registered(self) -> list[str]:
        """Application URIs registered here (and renewed in time)."""
        self.forget_stale()
        return [uri for uri in self.server.iserver._known_servers if uri != LDS_URI]

    async def __aenter__(self) -> DiscoveryServer:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()


async def register_forever(device: Any, url: str, period: float = 30.0, retry: float = 1.0) -> None:
    """Register ``device`` (a DeviceServer or an asyncua Server) with the LDS at ``url`` and
    renew every ``period`` s; retry every ``retry`` s while the LDS is unreachable. Runs until
    cancelled, then unregisters (best effort)."""
    server: Server = getattr(device, "server", device)
    registered = False
    try:
        while True:
            try:
                client = Client(url, timeout=2.0)
                await client.connect_sessionless()
                try:
                    await client.register_server(server)
                finally:
                    await client.disconnect_sessionless()
                if not registered:
                    log.info("registered %s with %s", getattr(device, "name", "server"), url)
                registered = True
                await asyncio.sleep(period)
            except (OSError, TimeoutError, ConnectionError, ua.UaError) as exc:
                log.info("cannot register with %s: %s; retrying", url, exc)
                await asyncio.sleep(retry)
    except asyncio.CancelledError:
        if registered:
            with contextlib.suppress(Exception):
                client = Client(url, timeout=1.0)
                await asyncio.wait_for(client.connect_sessionless(), 1.0)
                try:
                    await asyncio.wait_for(client.unregister_server(server), 1.0)
                finally:
                    await client.disconnect_sessionless()
        raise


async def find_servers(url: str, timeout: float = 5.0) -> list[ua.ApplicationDescription]:
    """FindServers at ``url``: every application description it knows."""
    client = Client(url, timeout=timeout)
    await asyncio.wait_for(client.connect_sessionless(), timeout)
    try:
        return await client.find_servers()
    finally:
        await client.disconnect_sessionless()


async def find_endpoints(url: str, timeout: float = 5.0) -> list[str]:
    """Endpoint URLs of the opcua-skills device servers registered with the LDS at ``url``."""
    out: list[str] = []
    for app in await find_servers(url, timeout):
        uri = app.ApplicationUri or ""
        if not uri.startswith(APP_PREFIX) or uri == LDS_URI or uri.startswith(APP_PREFIX + "orchestrator"):
            continue
        for ep in app.DiscoveryUrls or []:
            if ep.startswith("opc.tcp://") and ep not in out:
                out.append(ep)
                break
    return out
