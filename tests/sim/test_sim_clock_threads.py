"""Regression: an accelerated simulation starved worker threads of the GIL.

asyncua builds a server's address space in a worker thread; beside a running accelerated axis
that took 45 s instead of 1 s, so the demo hung while starting its third server.
"""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


def busy(n: int = 1_500_000) -> float:
    """Pure-Python work that needs the GIL all the time."""
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i % 7
    return time.perf_counter() - t


async def test_worker_thread_progresses_beside_an_accelerated_axis_server() -> None:
    loop = asyncio.get_running_loop()
    alone = await loop.run_in_executor(None, busy)
    spec = load_device(DEVICES / "axis.yaml")
    spec.sim["speed"] = "max"
    axis = DeviceServer(spec)
    await axis.start()
    try:
        t0 = axis.clock.now()
        t = time.perf_counter()
        await loop.run_in_executor(None, busy)
        beside = time.perf_counter() - t
        assert axis.clock.now() > t0  # the simulation really ran meanwhile
    finally:
        await axis.stop()
    # the starvation made this about 40x slower; a fair share of the GIL keeps it within a few x
    assert beside < 10 * alone + 0.2, (alone, beside)
