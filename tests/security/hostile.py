"""A hostile client's tools: real ``serve`` processes, and raw requests with any token.

``Cell`` runs the Station twice as ``opcua-skills serve`` subprocesses, once open and once secure (a
user for each role, a trusted client certificate ``victim`` and ``intruder``, an untrusted
``stranger``). ``ask`` sends any request on a client's connection with the authentication token
the attacker chooses, which asyncua's own client never does.
"""

from __future__ import annotations

import asyncio
import os
import re
import sys
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from contextlib import asynccontextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, TypeVar

from asyncua import Client, ua
from asyncua.ua.ua_binary import struct_from_binary

from opcua_skills.security.client import secure_client
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import TrustList, ensure_certificate
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import free_port

ROOT = Path(__file__).resolve().parents[2]
STATION = ROOT / "opcua_skills" / "devices" / "station.yaml"
USERS = {"olga": ("observer-pw", Role.OBSERVER), "otto": ("operator-pw", Role.OPERATOR),
         "erik": ("engineer-pw", Role.ENGINEER), "ada": ("admin-pw-1", Role.ADMIN)}
T = TypeVar("T")


@dataclass
class Served:
    """One ``serve`` process: its endpoint, its pid (for /proc), and how to reach its nodes."""

    proc: asyncio.subprocess.Process
    endpoint: str
    secure: bool

    def rss_kib(self) -> int:
        text = Path(f"/proc/{self.proc.pid}/status").read_text()
        match = re.search(r"^VmRSS:\s+(\d+) kB", text, re.M)
        assert match
        return int(match.group(1))


@dataclass
class Cell:
    state: Path
    open: Served
    secure: Served

    def config(self, user: str | None, password: str | None = None, app: str = "victim") -> SecurityConfig:
        pw = password if password is not None else (USERS[user][0] if user in USERS else None)
        return SecurityConfig(secure=True, state_dir=self.state / app, trust_dir=self.state / "pki" / "trusted",
                              users_file=self.state / "users.json", user=user, password=pw)

    @asynccontextmanager
    async def session(self, user: str | None = None, *, app: str = "victim", secure: bool | None = None,
                      timeout: float = 5) -> AsyncIterator[Client]:
        """A well-behaved, connected client: secure as ``user`` (when given) or open, anonymous."""
        served = self.secure if (secure if secure is not None else user is not None) else self.open
        client = Client(served.endpoint, timeout=timeout)
        if served.secure:
            await secure_client(client, self.config(user, app=app), name=app)
        await client.connect()
        try:
            yield client
        finally:
            try:
                await client.disconnect()
            except Exception:  # noqa: BLE001 - the server may have dropped a test's connection
                client.disconnect_socket()

    async def channel(self, served: Served, app: str | None = None, user: str | None = None) -> Client:
        """A connection with an open secure channel and no session (``app`` None: a None channel)."""
        client = Client(served.endpoint, timeout=5)
        if app is not None:
            await secure_client(client, self.config(user, app=app), name=app)
        await client.connect_socket()
        await client.send_hello()
        await client.open_secure_channel()
        return client


async def start(state: Path, *args: str) -> Served:
    port = free_port()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills", "serve", str(STATION), "--port", str(port), *args, cwd=ROOT,
        env={**os.environ, "OPCUA_SKILLS_STATE_DIR": str(state)}, stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.DEVNULL)
    assert proc.stdout is not None
    async with asyncio.timeout(60):
        while b"serving" not in (line := await proc.stdout.readline()):
            assert line, "the server exited before serving"
    return Served(proc, f"opc.tcp://127.0.0.1:{port}/", "--secure" in args)


async def stop(served: Served) -> None:
    if served.proc.returncode is None:
        served.proc.terminate()
        try:
            async with asyncio.timeout(10):
                await served.proc.wait()
        except TimeoutError:
            served.proc.kill()
            await served.proc.wait()


@asynccontextmanager
async def cell(state: Path) -> AsyncIterator[Cell]:
    users = UserStore(state / "users.json")
    for name, (password, role) in USERS.items():
        users.add(name, password, role)
    trust = TrustList(state / "pki" / "trusted")
    for app in ("victim", "intruder", "stranger"):
        own = ensure_certificate(state / app / "pki", f"urn:opcua-skills:{app}", client=True)
        if app != "stranger":
            trust.add(own.cert)
    opened, secured = await asyncio.gather(start(state), start(state, "--secure"))
    trust.add(state / "Station" / "pki" / "own" / "cert.der")  # the clients trust the server
    try:
        yield Cell(state, opened, secured)
    finally:
        await asyncio.gather(stop(opened), stop(secured))


async def ask(client: Client, request: Any, response_type: type[T], token: ua.NodeId | None = None) -> T:
    """Send ``request`` on ``client``'s connection with ``token`` (default: its own, which it keeps
    afterwards); a ServiceFault raises its status as ``UaStatusCodeError``."""
    protocol = client.uaclient.protocol
    assert protocol is not None
    own = protocol.authentication_token
    if token is not None:
        protocol.authentication_token = token
    try:
        data = await protocol.send_request(request)
    finally:
        protocol.authentication_token = own
    return struct_from_binary(response_type, data)  # type: ignore[no-any-return]


def token_of(client: Client) -> ua.NodeId:
    token: ua.NodeId = client.uaclient.protocol.authentication_token  # type: ignore[union-attr]
    return token


async def station_ns(client: Client) -> int:
    return int(await client.get_namespace_index("urn:opcua-skills:Station"))


def node(ns: int, path: str) -> ua.NodeId:
    return ua.NodeId(f"Station.{path}", ns)


def activate_request(user: str | None = None, password: str | None = None) -> ua.ActivateSessionRequest:
    request = ua.ActivateSessionRequest()
    if user is None:
        request.Parameters.UserIdentityToken = ua.AnonymousIdentityToken(PolicyId="anonymous")
    else:
        request.Parameters.UserIdentityToken = ua.UserNameIdentityToken(
            PolicyId="username", UserName=user, Password=(password or "").encode())
    return request


def read_request(*nodes: ua.NodeId, attribute: ua.AttributeIds = ua.AttributeIds.Value) -> ua.ReadRequest:
    request = ua.ReadRequest()
    request.Parameters.NodesToRead = [ua.ReadValueId(NodeId=n, AttributeId=attribute) for n in nodes]
    return request


async def latency(act: Callable[[], Awaitable[Any]], runs: int = 20) -> float:
    """The median time of ``act`` in seconds."""
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        await act()
        times.append(time.perf_counter() - started)
    return sorted(times)[len(times) // 2]


def with_user(config: SecurityConfig, user: str, password: str) -> SecurityConfig:
    return replace(config, user=user, password=password)
