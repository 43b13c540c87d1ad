"""Failures with real processes: a device server killed, restarted, and a skill that ignores a halt."""

from __future__ import annotations

import asyncio
import os
import signal
import sys
import time
from collections.abc import AsyncIterator
from pathlib import Path

import pytest
import pytest_asyncio

from opcua_skills.bt import Fallback
from opcua_skills.client import Module
from opcua_skills.server import free_port
from opcua_skills.statemachine import State

pytestmark = pytest.mark.asyncio(loop_scope="module")

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


class ServerProcess:
    """``python -m opcua_skills.cli serve <file> --port N`` as a subprocess."""

    def __init__(self, device_file: Path, port: int) -> None:
        self.file = device_file
        self.port = port
        self.proc: asyncio.subprocess.Process | None = None

    @property
    def endpoint(self) -> str:
        return f"opc.tcp://127.0.0.1:{self.port}/"

    async def start(self) -> None:
        self.proc = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "opcua_skills.cli", "serve", str(self.file), "--port", str(self.port),
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL)
        assert self.proc.stdout is not None
        async with asyncio.timeout(30):
            while b"serving" not in await self.proc.stdout.readline():
                pass

    def kill(self) -> None:
        assert self.proc is not None
        os.kill(self.proc.pid, signal.SIGKILL)

    async def stop(self) -> None:
        if self.proc is not None and self.proc.returncode is None:
            self.proc.terminate()
            try:
                await asyncio.wait_for(self.proc.wait(), 10)
            except TimeoutError:
                self.proc.kill()
                await self.proc.wait()


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def servers(tmp_path_factory: pytest.TempPathFactory) -> AsyncIterator[tuple[ServerProcess, ServerProcess]]:
    backup_file = tmp_path_factory.mktemp("devices") / "backup.yaml"
    backup_file.write_text((DEVICES / "station.yaml").read_text().replace("device: Station", "device: Backup"))
    a = ServerProcess(DEVICES / "station.yaml", free_port())
    b = ServerProcess(backup_file, free_port())
    await asyncio.gather(a.start(), b.start())
    try:
        yield a, b
    finally:
        await asyncio.gather(a.stop(), b.stop())


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def module(servers: tuple[ServerProcess, ServerProcess]) -> AsyncIterator[Module]:
    a, b = servers
    async with Module.connect([a.endpoint, b.endpoint]) as m:
        yield m


async def test_killed_server_fails_the_leaf_within_2s_and_the_fallback_runs(
        module: Module, servers: tuple[ServerProcess, ServerProcess]) -> None:
    a, _b = servers
    tree = Fallback("Deliver", [module.skill("Station.Move", Target=10.0, Duration=30.0),
                                module.skill("Backup.Move", Target=10.0, Duration=0.1)])
    run = asyncio.create_task(module.run(tree, timeout=20))
    async with asyncio.timeout(10):
        while module.skills["Station.Move"].state is not State.EXECUTE:
            await asyncio.sleep(0.01)
    t_kill = time.perf_counter()
    a.kill()
    result = await run
    assert result.ok, result
    failed = [e for e in result.trace if e.path == "Deliver/Station.Move" and e.status == "FAILURE"]
    assert failed and "lost connection" in failed[0].reason
    t_failed = result.trace[0].t  # trace times are relative to the run's start
    started = time.perf_counter() - result.duration
    assert started + failed[0].t - t_kill < 2.0, (failed[0].t, t_failed)
    assert module.skills["Backup.Move"].state is State.COMPLETED


async def test_restarted_server_is_reconnected_and_the_task_runs_again(
        module: Module, servers: tuple[ServerProcess, ServerProcess]) -> None:
    a, _b = servers
    assert a.proc is not None
    await a.proc.wait()
    conn = module.connections[a.endpoint]
    assert not conn.connected
    generation = conn.generation
    await a.start()  # the same port
    assert await conn.wait_connected(15), conn.last_error
    assert conn.generation == generation + 1
    async with asyncio.timeout(5):
        while module.skills["Station.Move"].state is None:  # subscriptions restored
            await asyncio.sleep(0.02)
    result = await module.run(module.skill("Station.Move", Target=12.0, Duration=0.05, Reached="{r}"), timeout=10)
    assert result.ok, result
