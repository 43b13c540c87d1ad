"""A run as BehaviorTree.CPP's ``.btlog`` file (its FileLogger2 format), which Groot2 replays.

    with BtLogWriter(tree, "run.btlog") as log:
        runner.add_visitor(log)
        await runner.run_until_done()

The file is ``BTCPP4-FileLogger2``, the protocol byte 1, the tree's XML with BehaviorTree.CPP's
metadata (``_uid`` per node, ``_fullpath`` per SubTree instance; int32 length first), the start
time (int64, microseconds since the epoch), then one 9-byte record per status change: 6 bytes of
microseconds since the start, the node's uid (uint16), its status (IDLE 0, RUNNING 1, SUCCESS 2,
FAILURE 3, SKIPPED 4), all little-endian. Uids number the nodes depth first from 1, as
BehaviorTree.CPP does. The writer is a Runner visitor: it records the statuses that changed in
each tick (a node that went RUNNING and back within one tick is not seen), over the nodes the
tree had when the writer was made.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Callable
from types import TracebackType
from typing import BinaryIO

from .core import Node, Status
from .xml import NodeRegistry, dump_xml

__all__ = ["MAGIC", "STATUS_CODES", "BtLogWriter", "node_uids"]

MAGIC = b"BTCPP4-FileLogger2"
STATUS_CODES = {Status.IDLE: 0, Status.RUNNING: 1, Status.SUCCESS: 2, Status.FAILURE: 3, Status.SKIPPED: 4}


def node_uids(tree: Node) -> dict[int, int]:
    """``id(node)`` -> uid, depth first from 1 (BehaviorTree.CPP's numbering)."""
    return {id(n): i for i, n in enumerate(tree.iterate(), 1)}


class BtLogWriter:
    """Writes ``tree``'s status changes to ``path`` (it must end in ``.btlog``, as in
    BehaviorTree.CPP); call it after every tick (a Runner visitor) and ``close()`` at the end."""

    def __init__(
        self,
        tree: Node,
        path: str | os.PathLike[str],
        registry: NodeRegistry | None = None,
        clock: Callable[[], float] = time.time,
    ) -> None:
        if not os.fspath(path).endswith(".btlog"):
            raise ValueError(f"{os.fspath(path)}: a BehaviorTree.CPP log file must end in .btlog")
        self.tree = tree
        self._clock = clock
        self._nodes = list(tree.iterate())
        uids = node_uids(tree)
        if len(uids) > 0xFFFF:
            raise ValueError(f"{tree.name} has {len(uids)} nodes; a .btlog numbers at most 65535")
        self._uids = [uids[id(n)] for n in self._nodes]
        self._last = [Status.IDLE] * len(self._nodes)
        xml = dump_xml(tree, registry, uids=uids).encode("utf-8")
        self._file: BinaryIO = open(path, "wb")  # noqa: SIM115 - closed by close()
        self._start = clock()
        self._file.write(MAGIC + b"\x01" + struct.pack("<i", len(xml)) + xml)
        self._file.write(struct.pack("<q", int(self._start * 1e6)))
        self(tree)

    def __call__(self, tree: Node) -> None:
        """Record the nodes whose status changed since the last call."""
        stamp: bytes | None = None
        last = self._last
        for i, n in enumerate(self._nodes):
            s = n.status
            if s is not last[i]:
                if stamp is None:
                    stamp = struct.pack("<q", int((self._clock() - self._start) * 1e6))[:6]
                self._file.write(stamp + struct.pack("<HB", self._uids[i], STATUS_CODES[s]))
                last[i] = s

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> BtLogWriter:
        return self

    def __exit__(self, et: type[BaseException] | None, ev: BaseException | None, tb: TracebackType | None) -> None:
        self.close()
