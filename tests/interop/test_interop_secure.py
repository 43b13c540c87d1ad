"""Secure mode from node-opcua (issue 7, item 2): a third-party stack over SignAndEncrypt.

``secure.mjs`` connects with a certificate the test made and the server trusts, checks the
server's certificate against its own trust folder, logs in by user name, and tries Start, a
parameter write and a CommandOp write. An Observer is refused each with BadUserAccessDenied and
StateCur stays Idle; an Operator starts the skill; a wrong password and anonymous get no session.
"""

from __future__ import annotations

import asyncio
import json
import os
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from cryptography.hazmat.primitives.serialization import Encoding
from test_interop_node_opcua import HERE, _require_node_opcua  # same folder (pytest puts it on sys.path)

from opcua_skills.model import load_device
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import TrustList, ensure_certificate, load_certificate_file
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio(loop_scope="module")

SCRIPT = HERE / "secure.mjs"
IDLE = 16
USERS = {"olga": ("observer-pw", Role.OBSERVER), "otto": ("operator-pw", Role.OPERATOR)}


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def secure_station(tmp_path_factory: pytest.TempPathFactory, devices_dir: Path
                         ) -> AsyncIterator[tuple[DeviceServer, dict[str, Path]]]:
    root = tmp_path_factory.mktemp("node-secure")
    config = SecurityConfig(secure=True, state_dir=root / "Station", trust_dir=root / "trusted",
                            users_file=root / "users.json")
    for name, (password, role) in USERS.items():
        UserStore(config.users_path).add(name, password, role)
    node_own = ensure_certificate(root / "node", "urn:opcua-skills:node-interop", client=True)
    files = {"pki": root / "node-pki", "cert": root / "node" / "cert.pem", "key": node_own.key}
    files["cert"].write_bytes(load_certificate_file(node_own.cert).public_bytes(Encoding.PEM))
    TrustList(config.trust_folder).add(node_own.cert)
    async with DeviceServer(load_device(devices_dir / "station.yaml"), security=config) as device:
        trusted = files["pki"] / "trusted" / "certs"
        trusted.mkdir(parents=True)
        server_cert = load_certificate_file(root / "Station" / "pki" / "own" / "cert.der")
        (trusted / "station.pem").write_bytes(server_cert.public_bytes(Encoding.PEM))
        yield device, files


async def _node_secure(station: tuple[DeviceServer, dict[str, Path]], user: str | None,
                       password: str | None = None, policy: str = "Basic256Sha256") -> dict[str, Any]:
    device, files = station
    node = _require_node_opcua()
    args = [str(SCRIPT), device.endpoint, "--pki", str(files["pki"]), "--cert", str(files["cert"]),
            "--key", str(files["key"]), "--policy", policy]
    if user:
        args += ["--user", user]
    env = {**os.environ, "OPCUA_PASSWORD": password if password is not None else USERS.get(user or "", ("",))[0]}
    proc = await asyncio.create_subprocess_exec(node, *args, cwd=HERE, env=env, stdout=asyncio.subprocess.PIPE,
                                                stderr=asyncio.subprocess.PIPE)
    out, err = await asyncio.wait_for(proc.communicate(), 45)
    assert proc.returncode == 0, err.decode()[-2000:]
    lines = [line for line in out.decode().splitlines() if line.startswith("{")]
    assert lines, f"no JSON from secure.mjs:\n{out.decode()[-2000:]}\n{err.decode()[-2000:]}"
    result: dict[str, Any] = json.loads(lines[-1])
    return result


async def test_node_opcua_observer_is_denied_every_command_and_write(secure_station: Any) -> None:
    seen = await _node_secure(secure_station, "olga")
    assert seen.get("session"), seen
    assert seen["start"] == "BadUserAccessDenied"
    assert seen["write_target"] == "BadUserAccessDenied"
    assert seen["write_command_op"] == "BadUserAccessDenied"
    assert seen["state_before"] == seen["state_after"] == IDLE
    assert seen["target_before"] == seen["target_after"]


@pytest.mark.parametrize("policy", ["Basic256Sha256", "Aes128_Sha256_RsaOaep", "Aes256_Sha256_RsaPss"])
async def test_node_opcua_operator_starts_a_skill_over_encrypted_traffic(secure_station: Any, policy: str) -> None:
    seen = await _node_secure(secure_station, "otto", policy=policy)
    assert seen.get("session"), seen
    assert seen["start"] == "Good"
    assert seen["write_target"] == "BadUserAccessDenied", "parameters are an Engineer's"
    assert seen["reset"] == "Good"


async def test_node_opcua_wrong_password_gets_no_session(secure_station: Any) -> None:
    seen = await _node_secure(secure_station, "otto", password="not-the-password")
    assert seen.get("channel") and not seen.get("session"), seen
    assert "BadUserAccessDenied" in seen["session_error"] or "BadIdentityToken" in seen["session_error"]


async def test_node_opcua_anonymous_gets_no_session(secure_station: Any) -> None:
    seen = await _node_secure(secure_station, None)
    assert seen.get("channel") and not seen.get("session"), seen
