"""``opcua-skills dashboard`` as a process: serves the devices it connects to, stops on SIGINT."""

from __future__ import annotations

import asyncio
import signal
import sys

import aiohttp
import pytest

from opcua_skills.server import DeviceServer

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(40)]


async def start(*args: str) -> tuple[asyncio.subprocess.Process, str]:
    proc = await asyncio.create_subprocess_exec(sys.executable, "-m", "opcua_skills.cli", "dashboard", *args,
                                                stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    assert proc.stdout is not None
    async with asyncio.timeout(20):
        while True:
            line = (await proc.stdout.readline()).decode()
            if not line:
                err = await proc.stderr.read() if proc.stderr else b""
                raise AssertionError(f"the dashboard ended: {err.decode()}")
            if line.startswith("dashboard at "):
                return proc, line.split()[2]


async def test_dashboard_command_serves_the_endpoints_devices_until_sigint(station: DeviceServer) -> None:
    proc, url = await start("--endpoint", station.endpoint, "--port", "0")
    try:
        assert url.startswith("http://127.0.0.1:")
        async with aiohttp.ClientSession() as http, http.get(url + "api/state") as r:
            state = await r.json()
        assert [d["device"] for d in state["devices"]] == ["Station"]
        assert state["tree"]["root"] is None
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = await asyncio.wait_for(proc.communicate(), 15)
    assert proc.returncode == 0, err.decode()
    assert "stopped" in out.decode()


async def test_a_network_host_is_served_only_when_asked_and_with_a_warning(station: DeviceServer) -> None:
    proc, url = await start("--endpoint", station.endpoint, "--port", "0", "--host", "0.0.0.0")
    proc.send_signal(signal.SIGINT)
    _out, err = await asyncio.wait_for(proc.communicate(), 15)
    assert "warning: serving the dashboard on 0.0.0.0" in err.decode()
    assert proc.returncode == 0
