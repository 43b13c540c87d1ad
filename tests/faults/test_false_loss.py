"""Loss detected right, not fast at any price (issue 19, item 3), with real processes.

- a device process stopped (SIGSTOP) for longer than a probe may be late: its kernel still
  acknowledges, so the link turns ``unsure`` - the running skill is not failed - and connected
  again when it continues (SIGCONT); stopped past the loss window, it is lost;
- the machine saturated by two busy-looping processes beside three devices and a running task:
  no connection is declared lost (a short run here; ``bench/scale.py`` runs 60 s).
(The opposite bound, a cut link reported within 2 s, is pinned by ``test_partition.py``.)
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import sys
import time
from pathlib import Path

import pytest
from fault_rig import DEVICES, Served

from opcua_skills.bt import Repeat
from opcua_skills.client import Module
from opcua_skills.client.connection import LinkState
from opcua_skills.statemachine import State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120), pytest.mark.exclusive]


def link_log(module: Module) -> list[tuple[str, LinkState]]:
    log: list[tuple[str, LinkState]] = []
    for conn in module.connections.values():
        conn.on_state(lambda c, state: log.append((c.name, state)))
    return log


async def test_stopped_device_is_unsure_not_lost_and_lost_past_the_window(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    assert served.proc is not None
    try:
        async with Module.connect([served.endpoint], loss_window=4.0) as module:
            links = link_log(module)
            conn = module.connections[served.endpoint]
            run = asyncio.create_task(module.run(module.skill("Station.Move", Target=5.0, Duration=6.0), timeout=60))
            async with asyncio.timeout(10):
                while module.skills["Station.Move"].state is not State.EXECUTE:
                    await asyncio.sleep(0.02)
            os.kill(served.proc.pid, signal.SIGSTOP)
            try:
                async with asyncio.timeout(3.0):
                    while conn.state is not LinkState.UNSURE:
                        await asyncio.sleep(0.02)
                await asyncio.sleep(1.0)
                assert conn.state is LinkState.UNSURE and not run.done()
            finally:
                os.kill(served.proc.pid, signal.SIGCONT)
            async with asyncio.timeout(5.0):
                while conn.state is not LinkState.CONNECTED:
                    await asyncio.sleep(0.02)
            result = await run
            assert result.ok, result
            assert LinkState.LOST not in [s for _n, s in links], links

            os.kill(served.proc.pid, signal.SIGSTOP)
            t_stop = time.monotonic()
            try:
                async with asyncio.timeout(10.0):
                    while conn.state is not LinkState.LOST:
                        await asyncio.sleep(0.02)
                took = time.monotonic() - t_stop
            finally:
                os.kill(served.proc.pid, signal.SIGCONT)
            assert 4.0 <= took < 7.0, took
            assert "keep-alive unanswered" in conn.last_error
    finally:
        await served.stop()


async def test_saturated_machine_declares_no_device_lost(tmp_path: Path) -> None:
    served = [Served(DEVICES / "station.yaml", tmp_path / str(i)) for i in range(3)]
    busy: list[asyncio.subprocess.Process] = []
    try:
        for s in served:
            await s.start()
        busy = [await asyncio.create_subprocess_exec(sys.executable, "-c", "while True: pass") for _ in range(2)]
        # the three copies serve one device name: one module per copy, as three cells would
        modules = [Module.connect([s.endpoint]) for s in served]
        for m in modules:
            await m.start()
        links = [link_log(m) for m in modules]
        runs = [asyncio.create_task(m.run(Repeat(m.skill("Station.Count", Duration=0.05), -1), timeout=10.0))
                for m in modules]
        done = await asyncio.gather(*runs)
        for m in modules:
            await m.close()
    finally:
        for p in busy:
            with contextlib.suppress(ProcessLookupError):
                p.kill()
            await p.wait()
        for s in served:
            await s.stop()
    lost = [(n, st) for log in links for n, st in log if st is LinkState.LOST]
    assert lost == [], lost
    for result in done:  # each run ends by its timeout, never by a failed skill
        assert "timed out after 10 s" in result.failure_reason, result
        assert not [e for e in result.trace if e.path.endswith("Station.Count") and e.status == "FAILURE"], result
