"""The containers' healthcheck (a session and a read of the device's state) and secure provisioning,
against real servers on 127.0.0.1 (no engine needed)."""

from __future__ import annotations

import asyncio
import os
import stat
import sys
from pathlib import Path

import pytest

from opcua_skills.containers.provision import provision
from opcua_skills.model import load_device
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import TrustList
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer
from opcua_skills.server.host import free_port

DEVICES = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices"


async def health(endpoint: str, *args: str, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills.containers.health", endpoint, *args,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE, env={**os.environ, **(env or {})})
    out, err = await asyncio.wait_for(proc.communicate(), 30)
    assert proc.returncode is not None
    return proc.returncode, out.decode(), err.decode()


async def test_healthy_server_answers_with_its_device_state(station: DeviceServer) -> None:
    rc, out, err = await health(station.endpoint)
    assert rc == 0, err
    assert out.startswith("Station: ") and "Position=" in out and "Counter=" in out


async def test_no_server_is_unhealthy_with_the_reason() -> None:
    rc, out, err = await health(f"opc.tcp://127.0.0.1:{free_port()}/", "--timeout", "2")
    assert rc == 1 and out == ""
    assert err.startswith("unhealthy: opc.tcp://127.0.0.1:") and err.count("\n") == 1, err


@pytest.fixture
def secure_root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("OPCUA_SKILLS_STATE_DIR", str(tmp_path))
    return tmp_path


async def test_provisioned_secure_server_is_healthy_only_with_the_health_login(secure_root: Path) -> None:
    provision(["Station"])
    password = (secure_root / "health.password").read_text()
    async with DeviceServer(load_device(DEVICES / "station.yaml"), port=free_port(),
                            security=SecurityConfig(secure=True)) as device:
        rc, out, err = await health(device.endpoint, "--secure", env={"OPCUA_SKILLS_PASSWORD": password})
        assert rc == 0 and out.startswith("Station: "), err
        rc, _, err = await health(device.endpoint, "--secure", env={"OPCUA_SKILLS_PASSWORD": "wrong-password"})
        assert rc == 1 and "unhealthy" in err
        rc, _, err = await health(device.endpoint)  # no None endpoint
        assert rc == 1 and "unhealthy" in err


def test_provisioning_makes_certificates_trust_and_users_and_keeps_them(secure_root: Path) -> None:
    provision(["Press", "Feeder"])
    certs = {name: (secure_root / name / "pki" / "own" / "cert.der").read_bytes()
             for name in ("Press", "Feeder", "orchestrator", "health")}
    assert len(TrustList(secure_root / "pki" / "trusted").certificates()) == 4
    users = UserStore(secure_root / "users.json")
    assert {n: r.label for n, r in users.users().items()} == {"orchestrator": "Engineer", "health": "Observer"}
    passwords = {}
    for user in ("orchestrator", "health"):
        secret = secure_root / f"{user}.password"
        assert stat.S_IMODE(secret.stat().st_mode) == 0o600
        passwords[user] = secret.read_text()
        assert users.verify(user, passwords[user]) is not None
    lines = provision(["Press", "Feeder"])  # every `up` runs it again: nothing changes
    assert "user orchestrator: Engineer, kept" in lines
    assert {n: (secure_root / n / "pki" / "own" / "cert.der").read_bytes() for n in certs} == certs
    assert {u: (secure_root / f"{u}.password").read_text() for u in passwords} == passwords
    assert len(TrustList(secure_root / "pki" / "trusted").certificates()) == 4


async def test_a_shared_server_is_healthy_only_with_every_device_it_is_to_serve() -> None:
    from opcua_skills.server import ServerHost

    host = ServerHost("Shared", port=free_port())
    devices = [DeviceServer(load_device(DEVICES / "station.yaml").model_copy(update={"device": name}), shared=host,
                            journal=None) for name in ("Station", "Other")]
    for d in devices:
        await d.start()
    await host.start()
    try:
        rc, out, err = await health(host.endpoint, "--device", "Station", "--device", "Other")
        assert rc == 0, err
        assert {line.split(":")[0] for line in out.splitlines()} == {"Station", "Other"}
        rc, out, err = await health(host.endpoint, "--device", "Station", "--device", "Oven")
        assert rc == 1 and out == "" and err.count("\n") == 1, err
        assert "does not serve Oven" in err
    finally:
        for d in reversed(devices):
            await d.stop()
        await host.stop()
