"""The Groot2 publisher, driven by a client written from BehaviorTree.CPP's groot2_protocol.h:
multipart ZeroMQ request/reply, a 6-byte request header (protocol, type, uint32 id) echoed in a
22-byte reply header with the tree's UUID."""

from __future__ import annotations

import asyncio
import random
import struct
import xml.etree.ElementTree as ET
from collections.abc import AsyncIterator

import msgpack
import pytest
import pytest_asyncio
import zmq
import zmq.asyncio

from opcua_skills.bt import AlwaysSuccess, Blackboard, Sequence, SubTree
from opcua_skills.bt.groot2 import Groot2Publisher
from opcua_skills.bt.testing import TickCounter

pytestmark = pytest.mark.asyncio(loop_scope="module")


class Groot2Client:
    """What Groot2 sends: a REQ socket, one multipart request, one multipart reply."""

    def __init__(self, port: int) -> None:
        self.ctx = zmq.asyncio.Context()
        self.sock = self.ctx.socket(zmq.REQ)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.connect(f"tcp://127.0.0.1:{port}")

    async def request(self, kind: str, *parts: bytes) -> tuple[tuple[int, str, int, bytes], list[bytes]]:
        uid = random.getrandbits(32)
        await self.sock.send_multipart([struct.pack("<BBI", 2, ord(kind), uid), *parts])
        reply = await asyncio.wait_for(self.sock.recv_multipart(), 5)
        assert len(reply[0]) == 22, reply
        protocol, rkind, rid = struct.unpack_from("<BBI", reply[0])
        assert (protocol, chr(rkind), rid) == (2, kind, uid)
        return (protocol, chr(rkind), rid, reply[0][6:]), reply[1:]

    def close(self) -> None:
        self.sock.close()
        self.ctx.term()


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def served() -> AsyncIterator[tuple[Sequence, Groot2Publisher, Groot2Client]]:
    act = TickCounter(2, name="act")
    tree = Sequence("main", [AlwaysSuccess("first"), SubTree(Sequence("inner", [act]), "Inner", remap={"x": "{x}"})])
    tree.setup(Blackboard({"x": 1.5, "mode": "auto"}))
    async with Groot2Publisher(tree, port=0) as pub:
        client = Groot2Client(pub.port)
        yield tree, pub, client
        client.close()


async def test_full_tree_is_the_xml_with_uids(served: tuple[Sequence, Groot2Publisher, Groot2Client]) -> None:
    _tree, _pub, client = served
    (_, _, _, uuid), (xml,) = await client.request("T")
    assert len(uuid) == 16 and uuid[6] >> 4 == 4  # a version-4 UUID, as BT.CPP makes
    root = ET.fromstring(xml)
    uids = sorted(int(e.get("_uid", "0")) for e in root.iter() if e.get("_uid"))
    assert uids == [1, 2, 3, 4, 5]
    assert [b.get("_fullpath") for b in root.iter("BehaviorTree")] == ["", "Inner::3"]


async def test_status_and_recorded_transitions_follow_the_ticks(
        served: tuple[Sequence, Groot2Publisher, Groot2Client]) -> None:
    tree, pub, client = served
    _, (status,) = await client.request("S")
    assert [struct.unpack_from("<HB", status, i) for i in range(0, len(status), 3)] == [(u, 0) for u in range(1, 6)]
    _, (started,) = await client.request("r", b"start")
    assert int(started) > 0
    tree.tick()
    pub(tree)
    _, (status,) = await client.request("S")
    assert dict(struct.unpack_from("<HB", status, i) for i in range(0, len(status), 3)) == {1: 1, 2: 2, 3: 1, 4: 1, 5: 1}
    _, (trans,) = await client.request("t")
    records = [(struct.unpack_from("<H", trans, i + 6)[0], trans[i + 8]) for i in range(0, len(trans), 9)]
    assert records == [(1, 1), (2, 2), (3, 1), (4, 1), (5, 1)]
    tree.halt()
    pub(tree)
    _, (status,) = await client.request("S")
    assert dict(struct.unpack_from("<HB", status, i) for i in range(0, len(status), 3))[5] == 11  # IDLE from RUNNING
    _, rest = await client.request("r", b"stop")
    assert rest == []


async def test_blackboards_are_a_msgpack_map_by_tree(served: tuple[Sequence, Groot2Publisher, Groot2Client]) -> None:
    _tree, _pub, client = served
    _, (payload,) = await client.request("B", b"MainTree;Inner::3;Nowhere")
    dump = msgpack.unpackb(payload)
    assert dump["MainTree"] == {"x": 1.5, "mode": "auto"}
    assert set(dump) == {"MainTree", "Inner::3"}


async def test_hooks_are_refused_and_a_bad_header_is_an_error(
        served: tuple[Sequence, Groot2Publisher, Groot2Client]) -> None:
    _tree, _pub, client = served
    _, (hooks,) = await client.request("D")
    assert hooks == b"[]"
    await client.sock.send_multipart([struct.pack("<BBI", 2, ord("I"), 7), b'{"uid": 2}'])
    assert (await client.sock.recv_multipart())[0] == b"error"
    await client.sock.send_multipart([b"xx"])
    assert await client.sock.recv_multipart() == [b"error", b"wrong request header"]
