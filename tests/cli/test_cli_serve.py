"""``opcua-skills serve`` and ``opcua-skills schema`` as a user runs them: a real subprocess.

The server is started on a port the OS says is free, an asyncua client connects to the printed
endpoint, and SIGTERM must stop it cleanly (exit 0, no traceback). A broken device file must be
reported as ``file:line: reason`` with a non-zero exit.
"""

from __future__ import annotations

import asyncio
import json
import re
import shutil
import signal
import subprocess
import sys
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import pytest_asyncio
from asyncua import Client, ua

from opcua_skills.server import free_port

pytestmark = pytest.mark.asyncio(loop_scope="module")

ROOT = Path(__file__).resolve().parents[2]
STATION = ROOT / "devices" / "station.yaml"
STARTUP_TIMEOUT = 30.0
STOP_TIMEOUT = 15.0


def cli() -> list[str]:
    """The installed console script (next to this interpreter, or on PATH), else ``python -m``."""
    beside = Path(sys.executable).with_name("opcua-skills")
    if beside.exists():
        return [str(beside)]
    found = shutil.which("opcua-skills")
    return [found] if found else [sys.executable, "-m", "opcua_skills.cli"]


async def run(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the CLI to completion without blocking the event loop."""
    proc = await asyncio.create_subprocess_exec(*cli(), *args, cwd=ROOT, stdout=asyncio.subprocess.PIPE,
                                                stderr=asyncio.subprocess.PIPE)
    try:
        async with asyncio.timeout(30):
            out, err = await proc.communicate()
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
    return subprocess.CompletedProcess(list(args), proc.returncode or 0, out.decode(), err.decode())


@dataclass
class Served:
    proc: asyncio.subprocess.Process
    port: int
    banner: list[str] = field(default_factory=list)
    stdout_rest: str = ""
    stderr: str = ""


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def served() -> AsyncIterator[Served]:
    """``opcua-skills serve devices/station.yaml --port <free>``, read until it says it serves."""
    port = free_port()
    proc = await asyncio.create_subprocess_exec(
        *cli(), "serve", str(STATION), "--port", str(port), cwd=ROOT,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    assert proc.stdout is not None
    s = Served(proc, port)
    try:
        async with asyncio.timeout(STARTUP_TIMEOUT):
            while True:
                raw = await proc.stdout.readline()
                if not raw:
                    err = await proc.stderr.read() if proc.stderr else b""
                    pytest.fail(f"serve exited early ({await proc.wait()}): {s.banner}\n{err.decode()}")
                line = raw.decode().rstrip("\n")
                s.banner.append(line)
                if line.startswith("serving"):
                    break
        yield s
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()


async def test_serve_prints_endpoint_and_skills(served: Served) -> None:
    assert served.banner[0] == f"Station at opc.tcp://127.0.0.1:{served.port}/"
    skills = [m.group(1) for line in served.banner if (m := re.match(r"\s+skill (\w+)\(", line))]
    assert skills == ["Move", "Count", "Fail", "Hang"]
    move = next(line for line in served.banner if "skill Move(" in line)
    assert "Target: Double mm" in move and "Duration: Double s" in move and move.endswith("state Idle")


async def test_asyncua_client_connects_to_printed_endpoint(served: Served) -> None:
    endpoint = served.banner[0].split(" at ", 1)[1]
    async with Client(endpoint, timeout=10) as client:
        namespaces = await client.get_namespace_array()
        assert "urn:opcua-skills:types" in namespaces
        idx = namespaces.index("urn:opcua-skills:Station")
        state_cur = await client.get_node(ua.NodeId("Station.Skills.Move.StateCur", idx)).read_value()
        assert state_cur == 16  # Idle
        station = await client.nodes.objects.get_child(f"{idx}:Station")
        assert (await station.read_browse_name()).Name == "Station"


async def test_sigterm_stops_cleanly(served: Served) -> None:
    proc = served.proc
    proc.send_signal(signal.SIGTERM)
    async with asyncio.timeout(STOP_TIMEOUT):
        out, err = await proc.communicate()
    served.stdout_rest, served.stderr = out.decode(), err.decode()
    assert proc.returncode == 0, served.stderr
    assert "Traceback" not in served.stderr
    assert "stopped" in served.stdout_rest.splitlines()


async def test_broken_device_file_reports_file_line_reason(tmp_path: Path) -> None:
    lines = STATION.read_text(encoding="utf-8").splitlines()
    bad_line = next(i for i, text in enumerate(lines, 1) if "pre: [TargetSet]" in text)
    lines[bad_line - 1] = lines[bad_line - 1].replace("TargetSet", "NoSuchCondition")
    broken = tmp_path / "broken.yaml"
    broken.write_text("\n".join(lines) + "\n", encoding="utf-8")
    proc = await run("serve", str(broken), "--port", str(free_port()))
    assert proc.returncode != 0
    assert f"{broken}:{bad_line}: " in proc.stderr
    assert "NoSuchCondition" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert "serving" not in proc.stdout


async def test_invalid_yaml_reports_file_line(tmp_path: Path) -> None:
    broken = tmp_path / "bad.yaml"
    broken.write_text("device: X\nskills: [\n", encoding="utf-8")
    proc = await run("serve", str(broken), "--port", "0")
    assert proc.returncode != 0
    assert re.search(rf"{re.escape(str(broken))}:\d+: ", proc.stderr), proc.stderr
    assert "Traceback" not in proc.stderr


async def test_a_shared_server_registers_once_not_once_per_device() -> None:
    """``serve --shared --register``: one application, one registration (each device's made the
    discovery server renew the same ApplicationUri once per device)."""
    from opcua_skills.client.discovery import DiscoveryServer, find_endpoints

    async with DiscoveryServer() as lds:
        iserver = lds.server.iserver
        seen: list[str] = []
        register = iserver.register_server

        def counted(server: object, conf: object = None) -> None:
            seen.append(server.ServerUri)  # type: ignore[attr-defined]
            register(server, conf)

        iserver.register_server = counted
        port = free_port()
        proc = await asyncio.create_subprocess_exec(
            *cli(), "serve", str(STATION), str(ROOT / "devices" / "hmi.yaml"), "--shared", "--port", str(port),
            "--register", lds.endpoint, cwd=ROOT, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
        try:
            async with asyncio.timeout(STARTUP_TIMEOUT):
                while not seen:
                    await asyncio.sleep(0.05)
            await asyncio.sleep(1.0)  # any further registration would have come by now
            assert len(seen) == 1, seen
            assert await find_endpoints(lds.endpoint) == [f"opc.tcp://127.0.0.1:{port}/"]
        finally:
            proc.send_signal(signal.SIGTERM)
            async with asyncio.timeout(STOP_TIMEOUT):
                await proc.wait()


async def test_schema_prints_json_schema() -> None:
    proc = await run("schema")
    assert proc.returncode == 0, proc.stderr
    schema = json.loads(proc.stdout)
    assert isinstance(schema, dict)
    assert "properties" in schema
    assert "device" in schema["properties"]
