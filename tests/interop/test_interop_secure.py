"""Secure mode from node-opcua (issue 7, item 2): a third-party stack over SignAndEncrypt.

``secure.mjs`` connects with a certificate the test made and the server trusts, checks the
server's certificate against its own trust folder, logs in by user name, and tries Start, a
parameter write and a CommandOp write. An Observer is refused each with BadUserAccessDenied and
StateCur stays Idle; an Operator starts the skill; a wrong password and anonymous get no session.
``reconnect.mjs`` is cut off through a relay and comes back: node-opcua re-activates the same
session on a new secure channel, which nobody else could do while it was away.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import os
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.crypto.security_policies import SecurityPolicyBasic256Sha256
from asyncua.ua.ua_binary import struct_from_binary
from asyncua.ua.uaerrors import UaStatusCodeError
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
        files["trusted"] = config.trust_folder
        files["server_cert"] = root / "Station" / "pki" / "own" / "cert.der"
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


# -- reconnect: node-opcua moves its session to a new secure channel --------------------------------

RECONNECT = HERE / "reconnect.mjs"
MOVED_TO = 77.5


class Proxy:
    """A TCP relay to the device server whose connections the test can cut, and refuse for a while."""

    def __init__(self, target_port: int) -> None:
        self.target_port = target_port
        self.refusing = False
        self.pipes: list[tuple[asyncio.StreamWriter, asyncio.StreamWriter]] = []
        self.server: asyncio.Server | None = None
        self.port = 0

    async def __aenter__(self) -> Proxy:
        self.server = await asyncio.start_server(self._relay, "127.0.0.1", 0)
        self.port = self.server.sockets[0].getsockname()[1]
        return self

    async def __aexit__(self, *exc: object) -> None:
        self.cut()
        assert self.server is not None
        self.server.close()

    async def _relay(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        if self.refusing:
            writer.transport.abort()
            return
        up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.target_port)
        self.pipes.append((writer, up_writer))

        async def pump(src: asyncio.StreamReader, dst: asyncio.StreamWriter) -> None:
            with contextlib.suppress(ConnectionError):
                while data := await src.read(65536):
                    dst.write(data)
                    await dst.drain()
            dst.transport.abort()

        await asyncio.gather(pump(reader, up_writer), pump(up_reader, writer))

    def cut(self) -> None:
        """Drop every relayed connection at once, both sides (a cable pulled)."""
        for down, up in self.pipes:
            down.transport.abort()
            up.transport.abort()
        self.pipes.clear()


async def _ask(client: Client, request: Any, response_type: type, token: ua.NodeId) -> Any:
    """Send ``request`` on ``client``'s channel with another session's authentication token."""
    protocol = client.uaclient.protocol
    assert protocol is not None
    protocol.authentication_token = token
    return struct_from_binary(response_type, await protocol.send_request(request))


async def _hostile_activation(endpoint: str, cert: Path, key: Path, user: str, password: str, token: ua.NodeId,
                              server_cert: Path) -> int:
    """ActivateSession of ``token`` over a new secure channel made with ``cert``: the status it gets."""
    client = Client(endpoint, timeout=5)
    client.application_uri = "urn:opcua-skills:intruder"
    await client.set_security(SecurityPolicyBasic256Sha256, str(cert), str(key), server_certificate=str(server_cert),
                              mode=ua.MessageSecurityMode.SignAndEncrypt)
    await client.connect_socket()
    try:
        await client.send_hello()
        await client.open_secure_channel()
        request = ua.ActivateSessionRequest()
        request.Parameters.UserIdentityToken = ua.UserNameIdentityToken(
            PolicyId="username", UserName=user, Password=password.encode())
        try:
            await _ask(client, request, ua.ActivateSessionResponse, token)
        except UaStatusCodeError as err:
            return int(err.code)
        return ua.StatusCodes.Good
    finally:
        client.disconnect_socket()


@pytest.mark.timeout(60)
async def test_node_opcua_reactivates_its_session_on_a_new_channel_and_an_intruder_cannot(
        secure_station: Any, tmp_path: Path) -> None:
    """node-opcua's reconnect re-activates the very session (same certificate and user) over a new
    secure channel, its subscription going on; while it is away, ActivateSession of its token from
    another trusted certificate, or from its own certificate with another user, is refused."""
    device, files = secure_station
    server = device.host.server
    ns = await server.get_namespace_index("urn:opcua-skills:Station")
    target = ua.NodeId("Station.Skills.Move.ParameterSet.Target", ns)
    intruder = ensure_certificate(tmp_path / "intruder", "urn:opcua-skills:intruder", client=True)
    TrustList(files["trusted"]).add(intruder.cert)
    node = _require_node_opcua()
    async with Proxy(device.host.port) as proxy:
        args = [str(RECONNECT), f"opc.tcp://127.0.0.1:{proxy.port}/", "--pki", str(files["pki"]),
                "--cert", str(files["cert"]), "--key", str(files["key"]), "--user", "otto",
                "--node", target.to_string(), "--value", str(MOVED_TO)]
        proc = await asyncio.create_subprocess_exec(node, *args, cwd=HERE, stdout=asyncio.subprocess.PIPE,
                                                    stderr=asyncio.subprocess.PIPE,
                                                    env={**os.environ, "OPCUA_PASSWORD": USERS["otto"][0]})
        assert proc.stdout is not None

        async def line(key: str) -> dict[str, Any]:
            async with asyncio.timeout(30):
                while text := (await proc.stdout.readline()).decode():  # type: ignore[union-attr]
                    if text.startswith("{") and key in (seen := json.loads(text)):
                        return seen  # type: ignore[no-any-return]
            raise AssertionError(f"reconnect.mjs ended before {key!r}: {(await proc.stderr.read()).decode()[-2000:]}")  # type: ignore[union-attr]

        try:
            ready = await line("ready")
            token = ua.NodeId(bytes.fromhex(ready["token"]), 0, ua.NodeIdType.ByteString)
            proxy.refusing = True
            proxy.cut()
            await asyncio.sleep(0.3)  # the server sees the connection go; the session waits, detached
            server_cert = files["server_cert"]
            other_cert = await _hostile_activation(device.endpoint, intruder.cert, intruder.key, "otto",
                                                   USERS["otto"][0], token, server_cert)
            assert other_cert == ua.StatusCodes.BadSecurityChecksFailed
            other_user = await _hostile_activation(device.endpoint, files["cert"], files["key"], "olga",
                                                   USERS["olga"][0], token, server_cert)
            assert other_user in (ua.StatusCodes.BadApplicationSignatureInvalid,
                                  ua.StatusCodes.BadIdentityChangeNotSupported)
            proxy.refusing = False
            await line("reconnected")
            await server.get_node(target).write_value(ua.Variant(MOVED_TO, ua.VariantType.Double))
            seen = await line("stack")
        finally:
            if proc.returncode is None:
                with contextlib.suppress(ProcessLookupError):
                    proc.kill()
            await proc.wait()
    print(f"\nnode-opcua after the reconnect: {seen}; refused: {other_cert:#x}, {other_user:#x}")
    assert "error" not in seen, seen
    assert seen["connection_lost"] and seen["same_session"], seen
    assert MOVED_TO in seen["values_after"]
    assert seen["read"] == "Good"
