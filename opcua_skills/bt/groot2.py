"""Groot2 watches a running tree: BehaviorTree.CPP's Groot2 publisher protocol over ZeroMQ.

    async with Groot2Publisher(tree, port=1667) as groot:
        runner.add_visitor(groot)        # statuses after every tick
        await runner.run_until_done()

Groot2 connects to ``tcp://HOST:PORT`` (request/reply); ``PORT + 1`` is bound for the publish
socket as BehaviorTree.CPP 4.10 does (which, like it, sends nothing there). Every request is a multipart message whose first part is the 6-byte header
(protocol 2, request type, uint32 id, little-endian); the reply repeats it and adds this
publisher's 16-byte tree UUID, then the payload:

- ``T`` the tree as XML with ``_uid``/``_fullpath`` metadata (as ``dump_xml(uids=...)``);
- ``S`` the statuses: per node its uid (uint16) and a status byte (IDLE 0, RUNNING 1, SUCCESS 2,
  FAILURE 3, SKIPPED 4; back to IDLE from X: 10 + X);
- ``B`` the blackboards named in part 2 (``;``-separated: the main tree ID or a SubTree's
  ``_fullpath``), as a msgpack map of name -> {key: value};
- ``r`` start/stop recording (part 2), ``t`` the transitions recorded since the last ``t`` (9
  bytes each: 6 bytes of microseconds since the start of recording, uid, status);
- ``D`` the hooks (none: ``[]``), ``A``/``X`` remove/disable all hooks (nothing to do).

Breakpoints and node replacement (``I``, ``R``, ``U``) are answered with an error reply: this
publisher observes and never changes a run. Needs the ``groot2`` extra (pyzmq, msgpack).
"""

from __future__ import annotations

import asyncio
import os
import struct
import time
from collections import deque
from types import TracebackType
from typing import Any

from .blackboard import Blackboard
from .btlog import STATUS_CODES, node_uids
from .core import IDLE, Node, Status
from .subtree import SubTree
from .xml import NodeRegistry, dump_xml

__all__ = ["PROTOCOL", "Groot2Publisher"]

PROTOCOL = 2
_HEADER = struct.Struct("<BBI")


class Groot2Publisher:
    """Serves ``tree`` to Groot2 on ``host:port`` (port 0: one the OS chooses, with ``port + 1``
    free for the publisher socket); call it after every tick (a Runner visitor)."""

    def __init__(
        self,
        tree: Node,
        port: int = 1667,
        host: str = "127.0.0.1",
        registry: NodeRegistry | None = None,
        main_tree_id: str = "MainTree",
    ) -> None:
        self.tree = tree
        self.host = host
        self.port = port
        uids = node_uids(tree)
        if len(uids) > 0xFFFF:
            raise ValueError(f"{tree.name} has {len(uids)} nodes; Groot2 numbers at most 65535")
        self._nodes = list(tree.iterate())
        self._status = bytearray()
        for n in self._nodes:
            self._status += struct.pack("<HB", uids[id(n)], 0)
        self._uids = [uids[id(n)] for n in self._nodes]
        self._last = [IDLE] * len(self._nodes)
        self._xml = dump_xml(tree, registry, main_tree_id, uids=uids).encode("utf-8")
        self._uuid = bytearray(os.urandom(16))
        self._uuid[6] = (self._uuid[6] & 0x4F) | 0x40
        self._uuid[8] = (self._uuid[8] & 0xBF) | 0x80
        self._main_tree_id = main_tree_id
        self._recording = False
        self._recording_start = 0.0
        self._transitions: deque[bytes] = deque(maxlen=1000)
        self._server: Any = None
        self._publisher: Any = None
        self._context: Any = None
        self._task: asyncio.Task[None] | None = None

    # -- statuses ------------------------------------------------------------------------------
    def __call__(self, tree: Node) -> None:
        """Take the statuses of this tick."""
        last = self._last
        buf = self._status
        for i, n in enumerate(self._nodes):
            s = n.status
            if s is last[i]:
                continue
            code = 10 + STATUS_CODES[last[i]] if s is IDLE else STATUS_CODES[s]
            buf[3 * i + 2] = code
            last[i] = s
            if self._recording:
                usec = int((time.time() - self._recording_start) * 1e6)
                self._transitions.append(struct.pack("<q", usec)[:6] + struct.pack("<HB", self._uids[i], STATUS_CODES[s]))

    def _blackboards(self) -> dict[str, Blackboard]:
        found: dict[str, Blackboard] = {}
        if self.tree.blackboard is not None:
            found[self._main_tree_id] = self.tree.blackboard
        uids = node_uids(self.tree)

        def walk(n: Node, inst: str) -> None:
            for c in n.children:
                if isinstance(c, SubTree) and c.scope is not None:
                    path = f"{inst}/{c.name}::{uids[id(c)]}" if inst else f"{c.name}::{uids[id(c)]}"
                    found[path] = c.scope
                    walk(c, path)
                else:
                    walk(c, inst)

        walk(self.tree, "")
        return found

    # -- serving -------------------------------------------------------------------------------
    async def start(self) -> Groot2Publisher:
        """Bind the sockets and answer requests in the background."""
        import zmq
        import zmq.asyncio

        self._context = zmq.asyncio.Context()
        for _ in range(20):
            server = self._context.socket(zmq.REP)
            server.setsockopt(zmq.LINGER, 0)
            if self.port == 0:
                port = server.bind_to_random_port(f"tcp://{self.host}", 49152, 65000)
            else:
                server.bind(f"tcp://{self.host}:{self.port}")
                port = self.port
            publisher = self._context.socket(zmq.PUB)
            publisher.setsockopt(zmq.LINGER, 0)
            try:
                publisher.bind(f"tcp://{self.host}:{port + 1}")
            except zmq.ZMQError:
                server.close()
                publisher.close()
                if self.port != 0:
                    raise
                continue
            self._server, self._publisher, self.port = server, publisher, port
            break
        else:
            raise OSError("no free pair of ports for the Groot2 publisher")
        self._task = asyncio.get_running_loop().create_task(self._serve(), name="groot2")
        return self

    async def _serve(self) -> None:
        while True:
            parts = await self._server.recv_multipart()
            await self._server.send_multipart(self._answer(parts))

    def _answer(self, parts: list[bytes]) -> list[bytes]:
        import msgpack

        if not parts or len(parts[0]) != _HEADER.size:
            return [b"error", b"wrong request header"]
        _protocol, kind, unique_id = _HEADER.unpack(parts[0])
        head = _HEADER.pack(PROTOCOL, kind, unique_id) + bytes(self._uuid)
        req = chr(kind)
        arg = parts[1] if len(parts) > 1 else None
        if req == "T":
            return [head, self._xml]
        if req == "S":
            return [head, bytes(self._status)]
        if req == "B":
            if arg is None:
                return [b"error", b"must be 2 parts message"]
            boards = self._blackboards()
            dump = {name: {k: _plain(v) for k, v in boards[name].items()}
                    for name in arg.decode("utf-8").split(";") if name in boards}
            return [head, msgpack.packb(dump)]
        if req == "r":
            if arg == b"start":
                self._recording_start = time.time()
                self._transitions.clear()
                self._recording = True
                return [head, str(int(self._recording_start * 1e6)).encode()]
            if arg == b"stop":
                self._recording = False
                return [head]
            return [b"error", b"must be 2 parts message"]
        if req == "t":
            out = b"".join(self._transitions)
            self._transitions.clear()
            return [head, out]
        if req == "D":
            return [head, b"[]"]
        if req in ("A", "X"):
            return [head]
        return [b"error", f"request {req!r} is not supported: this publisher only observes".encode()]

    async def close(self) -> None:
        task = self._task
        if task is not None:
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
            self._task = None
        for sock in (self._server, self._publisher):
            if sock is not None:
                sock.close()
        if self._context is not None:
            self._context.term()
        self._server = self._publisher = self._context = None

    async def __aenter__(self) -> Groot2Publisher:
        return await self.start()

    async def __aexit__(self, et: type[BaseException] | None, ev: BaseException | None,
                        tb: TracebackType | None) -> None:
        await self.close()


def _plain(v: Any) -> Any:
    if v is None or isinstance(v, bool | int | float | str):
        return v
    if isinstance(v, Status):
        return v.value
    if isinstance(v, list | tuple):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    return repr(v)
