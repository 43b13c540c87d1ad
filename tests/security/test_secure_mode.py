"""Secure mode (DESIGN section 10, issue 7 items 1-2) over real loopback OPC UA with asyncua.

One secure Station per module: only Sign and SignAndEncrypt endpoints, UserName tokens checked
against a user file, client certificates checked against a trust folder, and each call and write
checked against the caller's role. Every refusal is read back: nothing changed.
"""

from __future__ import annotations

import asyncio
import json
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client, ua
from asyncua.ua.uaerrors import UaStatusCodeError

from opcua_skills.client import Module
from opcua_skills.client.composite import CompositeSkill
from opcua_skills.model import load_device
from opcua_skills.security.client import POLICIES, secure_client
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.pki import TrustList
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer
from opcua_skills.server.limits import KeyOperationBudget

IDLE, COMPLETED = 16, 131072
PASSWORDS = {"olga": ("observer-pw", Role.OBSERVER), "otto": ("operator-pw", Role.OPERATOR),
             "erik": ("engineer-pw", Role.ENGINEER), "ada": ("admin-pw-1", Role.ADMIN)}


@dataclass
class SecureCell:
    device: DeviceServer
    root: Path
    server_config: SecurityConfig

    def client_config(self, user: str | None, password: str | None = None, **kw: Any) -> SecurityConfig:
        """A trusted client's settings (its certificate lives under ``root/<name>``)."""
        pw = password if password is not None else (PASSWORDS[user][0] if user in PASSWORDS else None)
        return replace(self.server_config, state_dir=self.root / "tester", user=user, password=pw, **kw)

    async def connect(self, config: SecurityConfig, name: str = "tester") -> Client:
        client = Client(self.device.endpoint, timeout=5)
        await secure_client(client, config, name=name)
        await client.connect()
        return client


@pytest.fixture(scope="module")
def secure_root(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("secure")


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def cell(secure_root: Path, devices_dir: Path) -> AsyncIterator[SecureCell]:
    text = (devices_dir / "station.yaml").read_text()
    text = text.replace("Error:    {type: Boolean,", "Error:    {type: Boolean, writable: true,")
    device_file = secure_root / "station.yaml"
    device_file.write_text(text)
    config = SecurityConfig(secure=True, state_dir=secure_root / "Station", trust_dir=secure_root / "trusted",
                            users_file=secure_root / "users.json")
    users = UserStore(config.users_path)
    for name, (password, role) in PASSWORDS.items():
        users.add(name, password, role)
    async with DeviceServer(load_device(device_file), security=config,
                            journal=secure_root / "journal.jsonl") as device:
        trust = TrustList(config.trust_folder)
        trust.add(secure_root / "Station" / "pki" / "own" / "cert.der")  # the clients trust the server
        cell = SecureCell(device, secure_root, config)
        probe = Client(device.endpoint)
        await secure_client(probe, cell.client_config("olga"), name="tester")  # creates the tester's certificate
        trust.add(secure_root / "tester" / "pki" / "own" / "cert.der")  # and the server trusts the tester
        yield cell


@pytest_asyncio.fixture(loop_scope="module")
async def as_user(cell: SecureCell) -> AsyncIterator[Callable[[str], Any]]:
    clients: list[Client] = []

    async def connect(user: str) -> Client:
        client = await cell.connect(cell.client_config(user))
        clients.append(client)
        return client

    yield connect
    for client in clients:
        await client.disconnect()


async def _skill(client: Client, name: str) -> Any:
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    didx = await client.get_namespace_index("urn:opcua-skills:Station")
    return await client.nodes.objects.get_child([f"{didx}:Station", f"{tidx}:Skills", f"{didx}:{name}"])


async def _state_cur(client: Client, skill: Any) -> int:
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    return int(await (await skill.get_child(f"{tidx}:StateCur")).read_value())


async def _wait_state(client: Client, skill: Any, code: int, timeout: float = 5.0) -> None:
    deadline = asyncio.get_running_loop().time() + timeout
    while await _state_cur(client, skill) != code:
        assert asyncio.get_running_loop().time() < deadline, f"state stayed {await _state_cur(client, skill)}"
        await asyncio.sleep(0.01)


async def _snapshot(client: Client) -> dict[str, Any]:
    """Every state a refused call or write could have changed."""
    out: dict[str, Any] = {}
    for name in ("Move", "Count"):
        skill = await _skill(client, name)
        tidx = await client.get_namespace_index("urn:opcua-skills:types")
        out[name] = await _state_cur(client, skill)
        pset = await skill.get_child(f"{tidx}:ParameterSet")
        out[f"{name}.params"] = [await c.read_value() for c in await pset.get_children()]
    didx = await client.get_namespace_index("urn:opcua-skills:Station")
    for var in ("Counter", "Error", "Position"):
        node = await client.nodes.objects.get_child([f"{didx}:Station", f"{tidx}:State", f"{didx}:{var}"])
        out[var] = await node.read_value()
    return out


async def _node(client: Client, *path: str) -> Any:
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    didx = await client.get_namespace_index("urn:opcua-skills:Station")
    names = [p.replace("T:", f"{tidx}:").replace("D:", f"{didx}:") for p in path]
    return await client.nodes.objects.get_child(names)


# -- endpoints and authentication --------------------------------------------------------------

async def test_only_signed_and_encrypted_endpoints_are_offered(cell: SecureCell) -> None:
    endpoints = await Client(cell.device.endpoint).connect_and_get_server_endpoints()
    offered = {(e.SecurityPolicyUri.rsplit("#", 1)[-1], e.SecurityMode) for e in endpoints}
    policies = {"Basic256Sha256", "Aes128_Sha256_RsaOaep", "Aes256_Sha256_RsaPss"}
    modes = {ua.MessageSecurityMode.Sign, ua.MessageSecurityMode.SignAndEncrypt}
    assert offered == {(p, m) for p in policies for m in modes}
    tokens = {t.TokenType for e in endpoints for t in e.UserIdentityTokens}
    assert tokens == {ua.UserTokenType.UserName}, "no anonymous and no certificate-only login"


async def test_a_client_without_security_finds_no_endpoint(cell: SecureCell) -> None:
    """Secure mode refuses CreateSession itself over a None channel (before any endpoint matching)."""
    with pytest.raises(ua.UaError, match="BadSecurityModeRejected"):
        async with Client(cell.device.endpoint, timeout=3) as client:
            await client.nodes.server_state.read_value()


async def test_a_right_password_over_an_unsecured_channel_is_refused(cell: SecureCell) -> None:
    """asyncua opens a None channel for discovery; no session is created over it, none activates."""
    client = Client(cell.device.endpoint, timeout=3)
    await client.connect_socket()
    try:
        await client.send_hello()
        await client.open_secure_channel()
        params = ua.CreateSessionParameters(
            ClientDescription=ua.ApplicationDescription(ApplicationUri="urn:intruder",
                                                        ApplicationType=ua.ApplicationType.Client),
            EndpointUrl=cell.device.endpoint, SessionName="intruder", ClientNonce=b"0" * 32,
            RequestedSessionTimeout=10_000)
        with pytest.raises(ua.uaerrors.BadSecurityModeRejected):
            await client.uaclient.create_session(params)
        token = ua.UserNameIdentityToken(PolicyId="username", UserName="ada", Password=PASSWORDS["ada"][0].encode())
        with pytest.raises(ua.uaerrors.BadSessionIdInvalid):
            await client.uaclient.activate_session(ua.ActivateSessionParameters(UserIdentityToken=token))
    finally:
        client.disconnect_socket()


async def test_anonymous_is_refused_in_secure_mode(cell: SecureCell) -> None:
    with pytest.raises(ua.uaerrors.BadIdentityTokenRejected):
        client = await cell.connect(cell.client_config(None))
        await client.disconnect()


async def test_a_wrong_password_is_refused(cell: SecureCell) -> None:
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        client = await cell.connect(cell.client_config("otto", password="not-his-password"))
        await client.disconnect()


async def test_an_unknown_user_is_refused(cell: SecureCell) -> None:
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        client = await cell.connect(cell.client_config("mallory", password="whatever-pw"))
        await client.disconnect()


async def test_an_untrusted_client_certificate_is_refused(cell: SecureCell) -> None:
    stranger = replace(cell.client_config("otto"), state_dir=cell.root / "stranger")
    with pytest.raises(ua.uaerrors.BadCertificateUntrusted):
        client = await cell.connect(stranger, name="stranger")
        await client.disconnect()


async def test_a_server_the_client_does_not_trust_is_refused(cell: SecureCell, tmp_path: Path) -> None:
    """The orchestrator checks the server too: an empty trust folder refuses every server."""
    config = replace(cell.client_config("otto"), trust_dir=tmp_path / "empty")
    with pytest.raises(ua.uaerrors.BadCertificateUntrusted):
        client = await cell.connect(config)
        await client.disconnect()


@pytest.mark.parametrize("policy", sorted(POLICIES))
@pytest.mark.parametrize("mode", ["SignAndEncrypt", "Sign"])
async def test_a_skill_runs_end_to_end_over_every_policy(cell: SecureCell, policy: str, mode: str) -> None:
    client = await cell.connect(cell.client_config("otto", policy=policy, mode=mode))
    try:
        count = await _skill(client, "Count")
        await count.call_method("0:Start")
        await _wait_state(client, count, COMPLETED)
        await count.call_method("0:Reset")
        await _wait_state(client, count, IDLE)
        assert client.security_policy.Mode == ua.MessageSecurityMode[mode]
    finally:
        await client.disconnect()


# -- authorization per method and per write ------------------------------------------------------

OBSERVER_DENIED = [
    ("call Count.Start", lambda c: _call(c, "Count", "0:Start")),
    ("call Count.Halt", lambda c: _call(c, "Count", "0:Halt")),
    ("call Count.Reset", lambda c: _call(c, "Count", "0:Reset")),
    ("call Move.Start with arguments", lambda c: _call(c, "Move", "0:Start", 10.0, 0.0)),
    ("write Move.Target", lambda c: _write(c, ("D:Station", "T:Skills", "D:Move", "T:ParameterSet", "D:Target"),
                                           ua.Variant(5.0, ua.VariantType.Double))),
    ("write Count.CommandOp", lambda c: _write(c, ("D:Station", "T:Skills", "D:Count", "T:CommandOp"),
                                               ua.Variant(4, ua.VariantType.UInt32))),
    ("write State.Error", lambda c: _write(c, ("D:Station", "T:State", "D:Error"),
                                           ua.Variant(True, ua.VariantType.Boolean))),
    ("call SetError", lambda c: _call_device(c, "D:SetError", True)),
]


async def _call(client: Client, skill: str, method: str, *args: Any) -> None:
    node = await _skill(client, skill)
    await node.call_method(method, *args)


async def _call_device(client: Client, method: str, *args: Any) -> None:
    device = await _node(client, "D:Station")
    await device.call_method(await _node(client, "D:Station", "T:Methods", method), *args)


async def _write(client: Client, path: tuple[str, ...], value: ua.Variant) -> None:
    node = await _node(client, *path)
    await node.write_value(value)


@pytest.mark.parametrize("what,action", OBSERVER_DENIED, ids=[w for w, _ in OBSERVER_DENIED])
async def test_an_observer_is_denied_and_nothing_changes(as_user: Any, what: str, action: Any) -> None:
    client = await as_user("olga")
    before = await _snapshot(client)
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        await action(client)
    await asyncio.sleep(0.05)
    assert await _snapshot(client) == before


async def test_an_observer_may_browse_read_and_subscribe(as_user: Any) -> None:
    client = await as_user("olga")
    count = await _skill(client, "Count")
    tidx = await client.get_namespace_index("urn:opcua-skills:types")
    seen: list[Any] = []

    class Handler:
        def datachange_notification(self, node: Any, value: Any, data: Any) -> None:
            seen.append(value)

    sub = await client.create_subscription(ua.CreateSubscriptionParameters(RequestedPublishingInterval=0,
                                           RequestedLifetimeCount=300, RequestedMaxKeepAliveCount=10), Handler())
    await sub.subscribe_data_change(await count.get_child(f"{tidx}:StateCur"))
    for _ in range(100):
        if seen:
            break
        await asyncio.sleep(0.02)
    assert seen == [IDLE]
    await sub.delete()


OPERATOR_DENIED = [item for item in OBSERVER_DENIED
                   if item[0] in ("call Move.Start with arguments", "write Move.Target", "write State.Error")]


@pytest.mark.parametrize("what,action", OPERATOR_DENIED, ids=[w for w, _ in OPERATOR_DENIED])
async def test_an_operator_may_not_change_parameters_or_configuration(as_user: Any, what: str,
                                                                      action: Any) -> None:
    client = await as_user("otto")
    before = await _snapshot(client)
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        await action(client)
    assert await _snapshot(client) == before


async def test_an_operator_commands_skills_and_device_methods(as_user: Any, cell: SecureCell) -> None:
    client = await as_user("otto")
    count = await _skill(client, "Count")
    await count.call_method("0:Start")
    await _wait_state(client, count, COMPLETED)
    await count.call_method("0:Reset")
    await _wait_state(client, count, IDLE)
    await _write(client, ("D:Station", "T:Skills", "D:Count", "T:CommandOp"), ua.Variant(4, ua.VariantType.UInt32))
    await _wait_state(client, count, COMPLETED)
    await count.call_method("0:Reset")
    await _call_device(client, "D:SetError", False)
    journal = [json.loads(line) for line in (cell.root / "journal.jsonl").read_text().splitlines()]
    commanded = [(e["skill"], e["cause"], e.get("user")) for e in journal if e.get("skill") == "Count"
                 and e.get("cause") in ("Start", "Reset")]
    assert ("Count", "Start", "otto") in commanded, "the journal names who commanded a transition"
    assert all(user == "otto" for _, _, user in commanded)


async def test_an_engineer_parametrizes_and_configures(as_user: Any) -> None:
    client = await as_user("erik")
    move = await _skill(client, "Move")
    await _write(client, ("D:Station", "T:Skills", "D:Move", "T:ParameterSet", "D:Target"),
                 ua.Variant(12.5, ua.VariantType.Double))
    await move.call_method("0:Start")
    await _wait_state(client, move, COMPLETED)
    await move.call_method("0:Reset")
    await _wait_state(client, move, IDLE)
    await _call(client, "Move", "0:Start", ua.Variant(20.0, ua.VariantType.Double),
                ua.Variant(0.0, ua.VariantType.Double))
    await _wait_state(client, move, COMPLETED)
    await move.call_method("0:Reset")
    error = await _node(client, "D:Station", "T:State", "D:Error")
    await error.write_value(ua.Variant(True, ua.VariantType.Boolean))
    assert await error.read_value() is True
    await error.write_value(ua.Variant(False, ua.VariantType.Boolean))


async def test_a_denied_item_does_not_block_the_others_in_one_call_request(as_user: Any) -> None:
    """Per item, not per request: Count.Start runs while Move.Start with arguments is denied."""
    client = await as_user("otto")
    count, move = await _skill(client, "Count"), await _skill(client, "Move")
    start_count = await count.get_child("0:Start")
    start_move = await move.get_child("0:Start")
    request = ua.CallParameters()
    request.MethodsToCall = [
        ua.CallMethodRequest(ObjectId=move.nodeid, MethodId=start_move.nodeid,
                             InputArguments=[ua.Variant(1.0, ua.VariantType.Double),
                                             ua.Variant(0.0, ua.VariantType.Double)]),
        ua.CallMethodRequest(ObjectId=count.nodeid, MethodId=start_count.nodeid, InputArguments=[]),
    ]
    results = await client.uaclient.call(request.MethodsToCall)
    assert [r.StatusCode.name for r in results] == ["BadUserAccessDenied", "Good"]
    await _wait_state(client, count, COMPLETED)
    await count.call_method("0:Reset")
    assert await _state_cur(client, move) == IDLE


async def test_the_orchestrator_connects_with_its_certificate_and_user(cell: SecureCell) -> None:
    config = replace(cell.client_config("erik"), state_dir=cell.root / "orchestrator")
    probe = Client(cell.device.endpoint)
    await secure_client(probe, config)
    TrustList(cell.server_config.trust_folder).add(cell.root / "orchestrator" / "pki" / "own" / "cert.der")
    async with Module.connect([cell.device.endpoint], security=config) as module:
        result = await module.run(module.skill("Station.Count"), timeout=10)
        assert result.status.name == "SUCCESS", result
        # one interface at every level: a secure module publishes its composite skills securely
        published = await module.publish([CompositeSkill("CountTwice", lambda m: m.skill("Station.Count"))])
        endpoints = await Client(published.endpoint).connect_and_get_server_endpoints()
        assert {e.SecurityMode for e in endpoints} == {ua.MessageSecurityMode.Sign,
                                                       ua.MessageSecurityMode.SignAndEncrypt}


async def test_an_alarm_is_acknowledged_by_an_operator_not_an_observer(as_user: Any, cell: SecureCell) -> None:
    """Acknowledge needs the Operator role; the journal names who acknowledged."""
    operator, observer = await as_user("otto"), await as_user("olga")
    await _call_device(operator, "D:SetError", True)
    fault = await _node(operator, "D:Station", "D:Fault")
    active = await fault.get_child(["0:ActiveState", "0:Id"])
    for _ in range(200):
        if await active.read_value():
            break
        await asyncio.sleep(0.01)
    event_id = await (await fault.get_child("0:EventId")).read_value()
    acked = await fault.get_child(["0:AckedState", "0:Id"])
    args = (ua.Variant(event_id, ua.VariantType.ByteString), ua.Variant(ua.LocalizedText("ok"), ua.VariantType.LocalizedText))
    as_observer = observer.get_node(fault.nodeid)
    with pytest.raises(ua.uaerrors.BadUserAccessDenied):
        await as_observer.call_method(ua.NodeId(ua.ObjectIds.AcknowledgeableConditionType_Acknowledge), *args)
    assert await acked.read_value() is False
    await fault.call_method(ua.NodeId(ua.ObjectIds.AcknowledgeableConditionType_Acknowledge), *args)
    assert await acked.read_value() is True
    refreshed: list[Any] = []

    class Events:
        def event_notification(self, event: Any) -> None:
            refreshed.append(event)

    sub = await observer.create_subscription(20, Events())
    await sub.subscribe_events(observer.nodes.server, ua.NodeId(ua.ObjectIds.OffNormalAlarmType))
    await observer.get_node(ua.NodeId(ua.ObjectIds.ConditionType)).call_method(  # an Observer may refresh
        ua.NodeId(ua.ObjectIds.ConditionType_ConditionRefresh), ua.Variant(sub.subscription_id, ua.VariantType.UInt32))
    for _ in range(200):
        if refreshed:
            break
        await asyncio.sleep(0.01)
    assert refreshed and refreshed[0].EventId == await (await fault.get_child("0:EventId")).read_value()
    await sub.delete()
    await _call_device(operator, "D:SetError", False)
    journal = [json.loads(line) for line in (cell.root / "journal.jsonl").read_text().splitlines()]
    assert {"event": "alarm", "alarm": "Fault", "action": "acknowledged", "user": "otto", "comment": "ok"} in [
        {k: v for k, v in e.items() if k not in ("seq", "time", "device")} for e in journal]


async def test_a_trusted_peer_that_loops_connecting_is_refused_once_its_key_budget_is_spent(cell: SecureCell) -> None:
    """Each connect costs the server two private-key operations (the OPN's decryption, the
    CreateSession's signature); a trusted certificate looping reconnects could make it do that
    without end. Past its address's budget it gets BadTcpServerTooBusy; the budget refills.
    (A budget of 2 a second, 4 at once, so that any machine's client outruns it.)"""
    rate = 2.0
    policy = cell.device.host.sessions
    saved, policy.key_budget = policy.key_budget, KeyOperationBudget(rate)
    try:
        connected, refused, started = 0, None, asyncio.get_running_loop().time()
        while refused is None and connected < 40:
            try:
                client = await cell.connect(cell.client_config("olga"))
            except UaStatusCodeError as exc:
                refused = exc
                break
            connected += 1
            await client.disconnect()
        elapsed = asyncio.get_running_loop().time() - started
        assert refused is not None, f"{connected} connects from one address in {elapsed:.1f} s, none refused"
        assert refused.code == ua.StatusCodes.BadTcpServerTooBusy
        assert connected <= (2 * rate + rate * elapsed) / 2 + 1, (connected, elapsed)  # the burst, and the refill
        await asyncio.sleep(2 * rate / rate + 0.5)  # refilled
        client = await cell.connect(cell.client_config("olga"))
        await client.disconnect()
    finally:
        policy.key_budget = saved
