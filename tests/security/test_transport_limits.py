"""Transport limits under a flood (issue 7, item 4; asyncua issues #1962/#1963).

A device server runs as ``opcua-skills serve`` in a subprocess with the default ``ServerLimits``
(server/limits.py). Raw sockets speaking just enough OPC UA binary (HEL, OPN, MSG chunks with 'C'
continuation) then try to make it hold memory: connections beyond the cap, chunks declaring 1 GiB,
chunked GetEndpoints requests before any session (sent past the limits, and held just below them
without the final chunk). Throughout, a well-behaved asyncua client reads and calls, and must get
every answer; the server's RSS (``/proc/<pid>/status``, sampled every 20 ms) must stay within
``RSS_BOUND`` of its resting figure, and a new client must be served afterwards.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import os
import re
import struct
import sys
import time
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.common.utils import Buffer
from asyncua.ua.ua_binary import nodeid_to_binary, struct_from_binary, struct_to_binary

from opcua_skills.server import free_port
from opcua_skills.server.limits import DEFAULT_LIMITS, ServerLimits

ROOT = Path(__file__).resolve().parents[2]
LIMITS = DEFAULT_LIMITS
MIB = 1 << 20
#: Peak RSS growth allowed during the flood, above the server at rest with one client. The flood
#: holds HELD_CONNECTIONS messages just under max_message_size (about 4 MiB each) at once.
HELD_CONNECTIONS = 20
RSS_BOUND = HELD_CONNECTIONS * LIMITS.max_message_size * 2 + 40 * MIB  # 200 MiB
CHUNK = LIMITS.max_chunk_size
SECURITY_NONE = "http://opcfoundation.org/UA/SecurityPolicy#None"
_SOURCES = itertools.count()


# -- the server and its memory ---------------------------------------------------------------------


@dataclass
class Served:
    proc: asyncio.subprocess.Process
    endpoint: str
    port: int
    samples: list[int] = field(default_factory=list)

    def rss(self) -> int:
        return _status_kib(self.proc.pid, "VmRSS") * 1024

    def hwm(self) -> int:
        return _status_kib(self.proc.pid, "VmHWM") * 1024


def _status_kib(pid: int, key: str) -> int:
    text = Path(f"/proc/{pid}/status").read_text()
    match = re.search(rf"^{key}:\s+(\d+) kB", text, re.M)
    assert match, text
    return int(match.group(1))


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def served() -> AsyncIterator[Served]:
    port = free_port()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills.cli", "serve", str(ROOT / "devices" / "station.yaml"), "--port",
        str(port), cwd=ROOT, env=dict(os.environ), stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL)
    try:
        assert proc.stdout is not None
        async with asyncio.timeout(30):
            while b"serving" not in (line := await proc.stdout.readline()):
                assert line, "the server exited before serving"
        yield Served(proc, f"opc.tcp://127.0.0.1:{port}/", port)
    finally:
        if proc.returncode is None:
            proc.terminate()
            try:
                async with asyncio.timeout(10):
                    await proc.wait()
            except TimeoutError:
                proc.kill()
                await proc.wait()


# -- just enough OPC UA binary ------------------------------------------------------------------


def hello(endpoint: str) -> bytes:
    url = endpoint.encode()
    body = struct.pack("<IIIII", 0, CHUNK, CHUNK, 0, 0) + struct.pack("<i", len(url)) + url
    return b"HELF" + struct.pack("<I", 8 + len(body)) + body


def open_channel() -> bytes:
    req = ua.OpenSecureChannelRequest()
    req.Parameters.RequestType = ua.SecurityTokenRequestType.Issue
    req.Parameters.SecurityMode = ua.MessageSecurityMode.None_
    req.Parameters.ClientNonce = b""
    req.Parameters.RequestedLifetime = 3_600_000
    uri = SECURITY_NONE.encode()
    asym = struct.pack("<i", len(uri)) + uri + struct.pack("<ii", -1, -1)
    body = struct.pack("<I", 0) + asym + struct.pack("<II", 1, 1) + struct_to_binary(req)  # TypeId first
    return b"OPNF" + struct.pack("<I", 8 + len(body)) + body


def get_endpoints_start(declared_url_length: int) -> bytes:
    """The start of a GetEndpointsRequest whose EndpointUrl declares ``declared_url_length`` bytes."""
    req = ua.GetEndpointsRequest()
    head = struct_to_binary(req.RequestHeader)
    return (nodeid_to_binary(ua.NodeId(ua.ObjectIds.GetEndpointsRequest_Encoding_DefaultBinary)) + head
            + struct.pack("<i", declared_url_length))


def msg_chunk(kind: bytes, channel: int, token: int, seq: int, request: int, part: bytes) -> bytes:
    return b"MSG" + kind + struct.pack("<IIIII", 24 + len(part), channel, token, seq, request) + part


async def read_message(reader: asyncio.StreamReader) -> tuple[bytes, bytes]:
    header = await reader.readexactly(8)
    size = struct.unpack("<I", header[4:8])[0]
    return header[:3], await reader.readexactly(size - 8)


class Peer:
    """One raw connection."""

    def __init__(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        self.reader, self.writer = reader, writer
        self.channel = self.token = 0
        self.seq = 1

    @classmethod
    async def connect(cls, served: Served) -> Peer:
        """Connect from the next of eight loopback addresses, so the flood meets the server's total
        cap rather than its cap per address (``max_connections_per_peer``)."""
        source = f"127.0.0.{2 + next(_SOURCES) % 8}"
        reader, writer = await asyncio.open_connection("127.0.0.1", served.port, local_addr=(source, 0))
        return cls(reader, writer)

    async def hello(self, endpoint: str) -> bytes:
        """Send HEL; return the reply's type (b"ACK"), or b"" if the server closed the connection."""
        self.writer.write(hello(endpoint))
        with contextlib.suppress(ConnectionError):
            await self.writer.drain()
        try:
            async with asyncio.timeout(5):
                kind, _ = await read_message(self.reader)
        except (asyncio.IncompleteReadError, ConnectionError):
            return b""
        return kind

    async def open(self) -> None:
        self.writer.write(open_channel())
        await self.writer.drain()
        kind, body = await read_message(self.reader)
        assert kind == b"OPN", kind
        buf = Buffer(body[4:])
        struct_from_binary(ua.AsymmetricAlgorithmHeader, buf)
        struct_from_binary(ua.SequenceHeader, buf)
        response = struct_from_binary(ua.OpenSecureChannelResponse, buf)
        self.channel = response.Parameters.SecurityToken.ChannelId
        self.token = response.Parameters.SecurityToken.TokenId

    async def send_chunks(self, count: int, final: bool) -> int:
        """Send a chunked GetEndpoints request of ``count`` full chunks; return how many went out
        before the server closed the connection."""
        room = CHUNK - 24
        first = get_endpoints_start(100 * MIB)
        filler = b"\x00" * room
        sent = 0
        for i in range(count):
            part = (first + filler)[:room] if i == 0 else filler
            last = final and i == count - 1
            self.seq += 1
            self.writer.write(msg_chunk(b"F" if last else b"C", self.channel, self.token, self.seq, 2, part))
            try:
                await self.writer.drain()
            except ConnectionError:
                return sent
            sent += 1
            if self.reader.at_eof():
                return sent
        return sent

    async def error_code(self, timeout: float = 5.0) -> int | None:
        """The status code of an ERR message from the server (None if it closed without one)."""
        try:
            async with asyncio.timeout(timeout):
                while True:
                    kind, body = await read_message(self.reader)
                    if kind == b"ERR":
                        return int(struct.unpack("<I", body[:4])[0])
        except (asyncio.IncompleteReadError, ConnectionError, TimeoutError):
            return None

    async def closed_by_server(self, timeout: float) -> bool:
        try:
            async with asyncio.timeout(timeout):
                while await self.reader.read(65536):
                    pass
            return True
        except ConnectionError:
            return True
        except TimeoutError:
            return False

    def close(self) -> None:
        self.writer.close()


# -- the well-behaved client ----------------------------------------------------------------------


@dataclass
class Witness:
    answers: int = 0
    errors: list[str] = field(default_factory=list)
    latencies: list[float] = field(default_factory=list)


async def keep_asking(client: Client, stop: asyncio.Event, witness: Witness) -> None:
    """Read Move's state and call SetError(False) until told to stop; record every answer."""
    ns = await client.get_namespace_index("urn:opcua-skills:Station")
    state = client.get_node(ua.NodeId("Station.Skills.Move.StateCur", ns))
    methods = client.get_node(ua.NodeId("Station.Methods", ns))
    set_error = ua.NodeId("Station.Methods.SetError", ns)
    while not stop.is_set():
        t0 = time.perf_counter()
        try:
            async with asyncio.timeout(5):
                assert await state.read_value() == 16
                await methods.call_method(set_error, False)
            witness.answers += 1
        except Exception as exc:  # noqa: BLE001 - every failure is recorded and asserted on
            witness.errors.append(repr(exc))
        witness.latencies.append(time.perf_counter() - t0)
        await asyncio.sleep(0.05)


async def sample_rss(served: Served, stop: asyncio.Event) -> None:
    while not stop.is_set():
        served.samples.append(served.rss())
        await asyncio.sleep(0.02)


# -- the flood ----------------------------------------------------------------------------------


async def flood_connections(served: Served) -> tuple[int, int, float]:
    """Open 20 more connections than the cap allows, spread evenly over eight addresses (so none
    holds enough more than another to make room); return (acknowledged, refused with an ERR,
    slowest refusal)."""
    peers = [await Peer.connect(served) for _ in range(LIMITS.max_connections + 20)]
    t0 = time.perf_counter()
    kinds = await asyncio.gather(*(p.hello(served.endpoint) for p in peers))
    refused_after = time.perf_counter() - t0
    for p in peers:
        p.close()
    return kinds.count(b"ACK"), kinds.count(b"ERR"), refused_after


async def flood_oversized(served: Served, connections: int = 8) -> list[tuple[int | None, int]]:
    """Chunks that declare 1 GiB (one before HEL, the others after it); return (ERR code, bytes
    the server took before closing) per connection."""

    async def one(i: int) -> tuple[int | None, int]:
        peer = await Peer.connect(served)
        if i:
            assert await peer.hello(served.endpoint) == b"ACK"
        kind = b"HELF" if i == 0 else b"MSGF"
        junk = b"\xff" * 65536
        peer.writer.write(kind + struct.pack("<I", 1 << 30) + junk)
        await peer.writer.drain()
        code = await peer.error_code(timeout=5)  # read before sending more: a reset would drop the ERR
        sent = 8 + len(junk)
        for _ in range(127):  # up to 8 MiB in all, if the server kept taking it
            peer.writer.write(junk)
            try:
                await peer.writer.drain()
            except ConnectionError:
                break
            sent += len(junk)
            await asyncio.sleep(0.001)
        peer.close()
        return code, sent

    return await asyncio.gather(*(one(i) for i in range(connections)))


async def flood_chunks_past_the_limit(served: Served, connections: int = 10) -> list[tuple[int | None, int]]:
    """Chunked GetEndpoints requests of 100 full chunks (6.4 MiB, more than max_message_size and
    max_chunk_count) before any session: return (ERR code, chunks sent) per connection."""

    async def one() -> tuple[int | None, int]:
        peer = await Peer.connect(served)
        assert await peer.hello(served.endpoint) == b"ACK"
        await peer.open()
        sent = await peer.send_chunks(100, final=True)
        code = await peer.error_code()
        peer.close()
        return code, sent

    return await asyncio.gather(*(one() for _ in range(connections)))


async def hold_chunks_below_the_limit(served: Served, connections: int) -> list[Peer]:
    """Chunked GetEndpoints requests held just below max_message_size, never finished."""
    below = LIMITS.max_message_size // CHUNK - 2  # 62 chunks, about 3.9 MiB

    async def one() -> Peer:
        peer = await Peer.connect(served)
        assert await peer.hello(served.endpoint) == b"ACK"
        await peer.open()
        assert await peer.send_chunks(below, final=False) == below
        return peer

    return await asyncio.gather(*(one() for _ in range(connections)))


@pytest.mark.timeout(90)
async def test_flood_keeps_memory_bounded_and_a_good_client_answered(served: Served) -> None:
    async with Client(served.endpoint) as good:
        witness, stop = Witness(), asyncio.Event()
        await asyncio.sleep(0.5)
        rest = served.rss()
        asking = asyncio.create_task(keep_asking(good, stop, witness))
        sampling = asyncio.create_task(sample_rss(served, stop))
        t0 = time.perf_counter()
        try:
            # 84 connections: the good client holds one slot, so 63 get an ACK and 21 are closed
            acked, refused, refused_after = await flood_connections(served)
            assert (acked, refused) == (LIMITS.max_connections - 1, 21)
            assert refused_after < 5.0
            await asyncio.sleep(0.3)  # the server sees the 63 go
            # chunks that declare 1 GiB: an ERR (BadTcpMessageTooLarge) at once, the body never buffered
            for code, took in await flood_oversized(served):
                assert code == ua.StatusCodes.BadTcpMessageTooLarge
                assert took <= 2 * MIB
            # chunked discovery past the limits: BadRequestTooLarge after 4 MiB, connection closed
            # (how many chunks went out says little: loopback buffers take megabytes before the close)
            for code, _sent in await flood_chunks_past_the_limit(served):
                assert code == ua.StatusCodes.BadRequestTooLarge
            # chunked discovery held just below the limits: closed by the activation watchdog
            held = await hold_chunks_below_the_limit(served, HELD_CONNECTIONS)
            peak_held = max(served.samples[-5:] + [served.rss()])
            closed = await asyncio.gather(*(p.closed_by_server(LIMITS.activation_timeout_s + 5) for p in held))
            for p in held:
                p.close()
            assert all(closed), "held connections must be closed by the activation timeout"
        finally:
            stop.set()
            await asyncio.gather(asking, sampling)
        flood_s = time.perf_counter() - t0
        peak = max(served.samples)
        print(f"\nrest {rest / MIB:.1f} MiB, peak {peak / MIB:.1f} MiB (+{(peak - rest) / MIB:.1f}; "
              f"with {HELD_CONNECTIONS} held: {peak_held / MIB:.1f}), bound +{RSS_BOUND / MIB:.0f} MiB; "
              f"flood {flood_s:.1f} s, {witness.answers} answers, max latency {max(witness.latencies):.3f} s")
        assert peak - rest <= RSS_BOUND
        assert not witness.errors, witness.errors[:3]
        assert witness.answers >= flood_s / 0.5  # at least two answers a second throughout
        assert max(witness.latencies) < 3.0
    async with Client(served.endpoint) as after:  # a new client after the flood
        ns = await after.get_namespace_index("urn:opcua-skills:Station")
        assert await after.get_node(ua.NodeId("Station.Skills.Move.StateCur", ns)).read_value() == 16


def test_limits_are_configurable_and_checked() -> None:
    small = ServerLimits(max_message_size=MIB, max_chunk_count=17, max_connections=4, activation_timeout_s=2)
    assert small.transport_limits().max_message_size == MIB
    for bad in ({"max_connections": 0}, {"max_message_size": 0}, {"max_chunk_size": 1024},
                {"activation_timeout_s": 0}):
        with pytest.raises(ValueError):
            ServerLimits(**bad)  # type: ignore[arg-type]


async def test_a_host_applies_its_limits() -> None:
    """ServerHost takes a ServerLimits; with a cap of 2 the third connection (from a third
    address) is answered with an ERR and closed at accept."""
    from opcua_skills.server import ServerHost

    host = ServerHost("Capped", limits=ServerLimits(max_connections=2))
    await host.start()
    try:
        assert host.server.limits.max_message_size == DEFAULT_LIMITS.max_message_size
        served = Served(proc=None, endpoint=host.endpoint, port=host.port)  # type: ignore[arg-type]
        peers = [await Peer.connect(served) for _ in range(3)]
        kinds = [await p.hello(host.endpoint) for p in peers]
        assert kinds == [b"ACK", b"ACK", b"ERR"]
        for p in peers:
            p.close()
    finally:
        await host.stop()

