"""A network partition between orchestrator and device (issue 7, item 6), in network namespaces.

Two namespaces joined by a veth pair: the device (``opcua-skills serve`` bound to its veth
address) in one, the orchestrator (``partition_orchestrator.py``: a Module running
``retrying(Station.Move)``) in the other, each a subprocess under ``ip netns exec``. Mid-skill
the device's end of the link is set down - packets vanish, no reset reaches either side, the
only way to notice is the keep-alive probe - and later set up again. Pinned: the orchestrator
fails the leaf within DESIGN section 7's 2 s, reconnects when the link returns and completes the
task. Skipped, with the command's error, where namespaces cannot be created (not root, no ``ip``,
a container without CAP_SYS_ADMIN). Namespaces and processes are removed even if the test fails.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from fault_rig import DEVICES, FAILURE_BOUND_S, Served, transitions
from netns_rig import ip, netns_unavailable, pair

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120), pytest.mark.exclusive]

HERE = Path(__file__).resolve().parent


@pytest.fixture
def namespaces() -> Iterator[dict[str, str]]:
    """``dev`` and ``orc`` namespaces joined by a veth pair (dev_if 10.x.y.2 - orc_if 10.x.y.1)."""
    reason = netns_unavailable()
    if reason:
        pytest.skip(reason)
    with pair() as net:
        yield net


class Orchestrator:
    """partition_orchestrator.py under ``ip netns exec``; its JSON lines arrive in ``lines``."""

    def __init__(self) -> None:
        self.lines: list[dict[str, Any]] = []
        self.proc: asyncio.subprocess.Process | None = None
        self._reader: asyncio.Task[None] | None = None
        self._new = asyncio.Event()

    async def start(self, ns: str, endpoint: str) -> None:
        self.proc = await asyncio.create_subprocess_exec(
            "ip", "netns", "exec", ns, sys.executable, str(HERE / "partition_orchestrator.py"), endpoint, "2.0",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL, env=dict(os.environ))
        self._reader = asyncio.create_task(self._read())

    async def _read(self) -> None:
        assert self.proc is not None and self.proc.stdout is not None
        async for raw in self.proc.stdout:
            with contextlib.suppress(ValueError):
                self.lines.append(json.loads(raw))
                self._new.set()

    async def wait(self, event: str, timeout: float, **match: Any) -> dict[str, Any]:
        async with asyncio.timeout(timeout):
            while True:
                for line in self.lines:
                    if line["event"] == event and all(line.get(k) == v for k, v in match.items()):
                        return line
                self._new.clear()
                await self._new.wait()

    async def stop(self) -> None:
        if self.proc is not None and self.proc.returncode is None:
            self.proc.kill()
            await self.proc.wait()
        if self._reader is not None:
            await asyncio.gather(self._reader, return_exceptions=True)


async def test_partition_fails_the_skill_within_the_bound_and_the_task_recovers_with_the_link(
        namespaces: dict[str, str], tmp_path: Path) -> None:
    net = namespaces
    device = Served(DEVICES / "station.yaml", tmp_path, host=net["dev_ip"], netns=net["dev"])
    orchestrator = Orchestrator()
    try:
        await device.start()
        await orchestrator.start(net["orc"], device.endpoint)
        await orchestrator.wait("connected", 30)
        await orchestrator.wait("state", 10, state="Execute")
        await asyncio.sleep(0.3)
        t_cut = time.monotonic()
        ip("-n", net["dev"], "link", "set", net["dev_if"], "down")
        lost = await orchestrator.wait("link", FAILURE_BOUND_S + 2, state="lost")
        await asyncio.sleep(2.5)  # the partition lasts; the device finishes the move on its own
        ip("-n", net["dev"], "link", "set", net["dev_if"], "up")
        t_up = time.monotonic()
        back = await orchestrator.wait("link", 20, state="connected")
        result = await orchestrator.wait("result", 30)
    finally:
        await orchestrator.stop()
        await device.stop()
    failed = [(t, reason) for t, path, status, reason in result["trace"]
              if path.endswith("Station.Move") and status == "FAILURE"]
    assert failed, result
    assert "lost connection" in failed[0][1]
    assert failed[0][0] - t_cut < FAILURE_BOUND_S, (failed[0][0] - t_cut, lost["t"] - t_cut)
    assert result["ok"], result
    assert back["t"] - t_up < 10
    moves = transitions(device.journal(), "Move")
    assert moves.count(("Move", "Completing", "Completed")) == 2  # during the partition, and the re-run
    print(f"partition: leaf failed {failed[0][0] - t_cut:.2f} s after the cut, "
          f"reconnected {back['t'] - t_up:.2f} s after the link returned")
