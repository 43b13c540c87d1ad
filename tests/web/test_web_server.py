"""The dashboard's HTTP side without a browser: access rules, sessions, actions, coalescing.

Real device servers (Station, HMI) on 127.0.0.1 with OS ports, a real Module, a real aiohttp
server; the HTTP client is aiohttp's.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
import pytest_asyncio

from opcua_skills.bt import Sequence
from opcua_skills.client import Module
from opcua_skills.model import load_device
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer
from opcua_skills.web import Dashboard, Feed

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]


@pytest.fixture(scope="module")
def users(tmp_path_factory: pytest.TempPathFactory) -> UserStore:
    """The cell's user file, as the OPC UA servers use it in secure mode."""
    store = UserStore(tmp_path_factory.mktemp("users") / "users.json")
    store.add("olga", "observer-pw", Role.OBSERVER)
    store.add("otto", "operator-pw", Role.OPERATOR)
    store.add("erin", "engineer-pw", Role.ENGINEER)
    return store


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def module(devices_dir: Path) -> AsyncIterator[Module]:
    async with DeviceServer(load_device(devices_dir / "station.yaml")) as station, \
            DeviceServer(load_device(devices_dir / "hmi.yaml")) as hmi, \
            DeviceServer(load_device(devices_dir / "safety.yaml")) as safety:
        async with Module.connect([station.endpoint, hmi.endpoint, safety.endpoint], name="TestCell") as m:
            yield m


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def open_dash(module: Module) -> AsyncIterator[Dashboard]:
    async with Dashboard(module, port=0) as d:
        yield d


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def secure_dash(module: Module, users: UserStore) -> AsyncIterator[Dashboard]:
    async with Dashboard(module, port=0, users=users, session_idle_s=1.0) as d:
        yield d


async def post(http: aiohttp.ClientSession, url: str, body: Any) -> tuple[int, dict[str, Any]]:
    async with http.post(url, json=body) as r:
        return r.status, await r.json()


async def test_a_non_loopback_host_is_refused_unless_asked() -> None:
    with pytest.raises(ValueError, match="not a loopback address"):
        Dashboard(None, host="0.0.0.0")
    Dashboard(None, host="0.0.0.0", allow_remote=True)  # asked explicitly
    Dashboard(None, host="::1")


async def test_open_mode_serves_the_page_the_state_and_the_stream(open_dash: Dashboard) -> None:
    async with aiohttp.ClientSession() as http:
        async with http.get(open_dash.url) as r:
            assert r.status == 200
            assert "<script src=\"/static/app.js\">" in await r.text()
            assert "default-src 'self'" in r.headers["Content-Security-Policy"]
        for name in ("app.js", "style.css"):
            async with http.get(open_dash.url + "static/" + name) as r:
                assert r.status == 200 and len(await r.read()) > 1000
        async with http.get(open_dash.url + "api/session") as r:
            assert await r.json() == {"secure": False, "title": "TestCell", "user": "local", "role": "ADMIN",
                                      "can_stop": True, "can_act": True, "can_engineer": True}
        async with http.get(open_dash.url + "api/state") as r:
            state = await r.json()
        names = [d["device"] for d in state["devices"]]
        assert names == ["Station", "HMI", "Safety"]  # the order the endpoints were given
        hmi = state["devices"][1]
        assert hmi["panel"] == {"waiting": False, "request": "", "unit": "m", "range": [0.0, 1.0], "entry": 0.0}
        move = next(s for s in state["devices"][0]["skills"] if s["name"] == "Move")
        assert move["state"] == "Idle" and [p["name"] for p in move["parameters"]] == ["Target", "Duration"]
        assert [c["name"] for c in move["pre"]] == ["TargetSet"]
        events: list[str] = []
        async with http.get(open_dash.url + "api/events") as r:
            assert r.headers["Content-Type"].startswith("text/event-stream")
            async with asyncio.timeout(5):
                async for line in r.content:
                    if line.startswith(b"event: "):
                        events.append(line[7:].strip().decode())
                    if {"devices", "tree", "session", "log"} <= set(events):
                        break
    assert {"devices", "tree", "session", "log"} <= set(events)


async def test_requests_naming_another_host_or_origin_or_not_json_are_refused(open_dash: Dashboard) -> None:
    async with aiohttp.ClientSession() as http:
        async with http.get(open_dash.url, headers={"Host": "attacker.example"}) as r:
            assert r.status == 421  # DNS rebinding: a loopback dashboard answers loopback names only
        body = {"device": "Station", "method": "SetError", "args": [True]}
        async with http.post(open_dash.url + "api/call", json=body, headers={"Origin": "http://attacker.example"}) as r:
            assert r.status == 403
        async with http.post(open_dash.url + "api/call", data="device=Station") as r:
            assert r.status == 415


async def test_actions_go_over_opc_ua_and_refusals_carry_the_servers_reason(open_dash: Dashboard,
                                                                           module: Module) -> None:
    url = open_dash.url
    async with aiohttp.ClientSession() as http:
        status, body = await post(http, url + "api/call", {"device": "Station", "method": "SetError", "args": [True]})
        assert status == 200, body
        async with asyncio.timeout(5):
            while module.devices["Station"].state["Error"].current is not True:
                await asyncio.sleep(0.01)
        await post(http, url + "api/call", {"device": "Station", "method": "SetError", "args": [False]})
        # nothing waits for the operator: Confirm is refused by the HMI server, which says why
        status, body = await post(http, url + "api/answer", {"device": "HMI", "value": 0.5})
        assert status == 409 and body["status"] == "BadInvalidState"
        assert "no request is waiting for the operator" in body["error"], "the server's reason, from LastRefusal"
        status, body = await post(http, url + "api/answer", {"device": "HMI", "value": 7.0})
        assert status == 409 and body["status"] == "BadOutOfRange" and "allowed 0 to 1 m" in body["error"]
        status, body = await post(http, url + "api/answer", {"device": "HMI", "value": "abc"})
        assert status == 400
        status, body = await post(http, url + "api/answer", {"device": "Station", "value": 1.0})
        assert status == 404
        status, body = await post(http, url + "api/skill", {"skill": "Station.Move", "command": "Reset"})
        assert status == 409 and body["status"] == "BadInvalidState"  # Reset in Idle: not now
        status, body = await post(http, url + "api/skill", {"skill": "Station.Move", "command": "Start"})
        assert status == 400  # the tree starts skills, not the page
        status, body = await post(http, url + "api/skill", {"skill": "Nope.Move", "command": "Reset"})
        assert status == 404
    texts = [(e.kind, e.source, e.text, e.user) for e in open_dash.feed.log]
    assert ("action", "Station", "SetError(True)", "local") in texts
    assert any(k == "action" and t.startswith("answer 7 m refused: BadOutOfRange") for k, _s, t, _u in texts)
    assert any(k == "state" and s == "Station.Error" and t == "True" for k, s, t, _u in texts)


async def test_the_log_has_the_trees_result_and_the_servers_failure_reason(open_dash: Dashboard,
                                                                          module: Module) -> None:
    tree = Sequence("FailingTask", [module.skill("Station.Fail")])
    open_dash.show(tree)
    result = await module.run(tree, timeout=10)
    assert not result.ok
    await asyncio.sleep(0.1)  # one more sample of the tree, and the last notifications
    texts = [(e.kind, e.source, e.text) for e in open_dash.feed.log]
    assert ("failure", "Station.Fail", "failed: Fail always fails") in texts  # the server's FailureReason
    assert ("transition", "Station.Fail", "Idle → Starting") in texts
    assert any(k == "failure" and s == "Station.Fail" and "Fail always fails" in t and t != "failed: Fail always fails"
               for k, s, t in texts)  # the tree's failing leaf, with the reason the leaf gives
    assert any(k == "tree" and s == "FailingTask" and t.startswith("FAILURE: ") for k, s, t in texts)
    state = open_dash.observer.tree_json()
    assert state["name"] == "FailingTask" and state["status"] == "FAILURE"
    assert state["root"]["children"][0]["failure_reason"]
    open_dash.show(None)


async def test_secure_mode_observer_sees_operator_acts_sessions_expire(secure_dash: Dashboard) -> None:
    url = secure_dash.url
    call = {"device": "Station", "method": "SetError", "args": [False]}
    async with aiohttp.ClientSession() as anonymous:
        for path in ("api/state", "api/events"):
            async with anonymous.get(url + path) as r:
                assert r.status == 401
        status, _ = await post(anonymous, url + "api/call", call)
        assert status == 401
        status, body = await post(anonymous, url + "api/login", {"name": "otto", "password": "wrong"})
        assert status == 401 and body["error"] == "wrong name or password"

    async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as olga:  # cookies for 127.0.0.1
        async with olga.post(url + "api/login", json={"name": "olga", "password": "observer-pw"}) as r:
            assert r.status == 200 and (await r.json())["can_act"] is False
            cookie = r.headers["Set-Cookie"]
        assert "HttpOnly" in cookie and "SameSite=Strict" in cookie and "Path=/" in cookie
        async with olga.get(url + "api/state") as r:
            body = await r.json()
            assert r.status == 200 and [d["device"] for d in body["devices"]] == ["Station", "HMI", "Safety"]
        for path, body in (("api/call", call), ("api/answer", {"device": "HMI", "value": 0.5}),
                           ("api/skill", {"skill": "Station.Move", "command": "Reset"})):
            status, answer = await post(olga, url + path, body)
            assert status == 403, (path, answer)

    async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as otto:
        status, body = await post(otto, url + "api/login", {"name": "otto", "password": "operator-pw"})
        assert status == 200 and body == {"user": "otto", "role": "OPERATOR", "can_act": True}
        status, body = await post(otto, url + "api/call", call)  # a device method: an Engineer's
        assert status == 403 and "needs an Engineer" in body["error"]
    async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as erin:
        status, body = await post(erin, url + "api/login", {"name": "erin", "password": "engineer-pw"})
        assert status == 200
        status, body = await post(erin, url + "api/call", call)
        assert status == 200, body
        await asyncio.sleep(1.2)  # idle longer than session_idle_s
        status, body = await post(erin, url + "api/call", call)
        assert status == 401
    texts = [(e.kind, e.text, e.user) for e in secure_dash.feed.log]
    assert ("action", "SetError(False)", "erin") in texts
    assert any(k == "refusal" and "olga (Observer) may not act" in t for k, t, _u in texts)
    assert any(k == "refusal" and "otto (Operator) may not call Station.SetError" in t for k, t, _u in texts)


async def login(http: aiohttp.ClientSession, url: str, name: str, password: str) -> None:
    status, body = await post(http, url + "api/login", {"name": name, "password": password})
    assert status == 200, body


async def test_anyone_stops_an_operator_releases_and_the_alarm_latches_until_acknowledged(
        secure_dash: Dashboard) -> None:
    url = secure_dash.url
    assert secure_dash.module is not None
    safety = secure_dash.module.devices["Safety"]
    async with aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as olga, \
            aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as otto:
        await login(olga, url, "olga", "observer-pw")
        await login(otto, url, "otto", "operator-pw")
        async with olga.get(url + "api/session") as r:
            assert await r.json() == {"secure": True, "title": "TestCell", "user": "olga", "role": "OBSERVER",
                                      "can_stop": True, "can_act": False, "can_engineer": False}
        status, body = await post(olga, url + "api/call", {"device": "Safety", "method": "TriggerEmergencyStop"})
        assert status == 200, body  # anyone logged in may stop
        async with asyncio.timeout(5):
            while not [a for a in secure_dash.alarms.alarms if a.source == "Safety"]:
                await asyncio.sleep(0.02)
        alarm = [a for a in secure_dash.alarms.alarms if a.source == "Safety"][-1]
        # from the Safety server's OPC UA alarm (its EmergencyStop TripAlarm), not from its state
        assert (alarm.source, alarm.cause, alarm.severity) == ("Safety", "EmergencyStop", 1000)
        assert alarm.active and alarm.text.startswith("Emergency stop pressed on Safety")
        status, body = await post(olga, url + "api/call", {"device": "Safety", "method": "ReleaseEmergencyStop"})
        assert status == 403 and "needs an Operator" in body["error"]
        assert safety.state["EmergencyStop"].current is True
        status, body = await post(olga, url + "api/alarm", {"id": alarm.id})
        assert status == 403
        for method in ("ReleaseEmergencyStop", "AcknowledgeSafety"):
            status, body = await post(otto, url + "api/call", {"device": "Safety", "method": method})
            assert status == 200, (method, body)
        async with asyncio.timeout(5):
            while alarm.active:
                await asyncio.sleep(0.02)
        async with otto.get(url + "api/state") as r:  # cleared, but latched until acknowledged
            listed = next(a for a in (await r.json())["alarms"] if a["id"] == alarm.id)
        assert listed["id"] == alarm.id and listed["active"] is False and listed["acknowledged_at"] is None
        for bad in ({"id": "1"}, {"id": 10_000}):
            status, _ = await post(otto, url + "api/alarm", bad)
            assert status in (400, 404)
        status, body = await post(otto, url + "api/alarm", {"id": alarm.id})
        assert status == 200, body
        assert alarm.acknowledged_by == "otto" and alarm.acknowledged_at is not None
        # on the server: acknowledged and (cleared) confirmed by the condition's own methods, so it
        # is no longer retained; otto's name is in the comment the Safety server journalled
        assert secure_dash.module.alarms.find("Safety.EmergencyStop") is None and alarm.needs == ""
        status, body = await post(otto, url + "api/alarm", {"id": alarm.id})
        assert status == 200, body  # idempotent


async def test_a_fast_topic_is_coalesced_and_the_latest_value_always_arrives() -> None:
    feed = Feed(min_interval=0.04)
    value = {"n": 0}
    feed.topic("tree", lambda: dict(value))
    received: list[tuple[float, int]] = []

    async def consume() -> None:
        async for event, text in feed.stream(("tree",)):
            if event == "tree":
                received.append((time.monotonic(), json.loads(text)["n"]))

    task = asyncio.create_task(consume())
    t0 = time.monotonic()
    for n in range(1, 101):  # 100 changes at about 200 Hz
        value["n"] = n
        feed.touch("tree")
        await asyncio.sleep(0.005)
    await asyncio.sleep(0.1)
    feed.close()
    await asyncio.wait_for(task, 2)
    elapsed = time.monotonic() - t0
    assert received[-1][1] == 100  # the latest value is never lost
    assert len(received) <= elapsed / 0.04 + 2  # at most one per min_interval
    gaps = [b[0] - a[0] for a, b in zip(received, received[1:], strict=False)]
    assert min(gaps) >= 0.035


async def test_a_quiet_stream_sends_keepalives_and_ends_when_the_feed_closes() -> None:
    feed = Feed(keepalive_s=0.05)
    feed.topic("tree", lambda: {"n": 1})
    events: list[str] = []

    async def consume() -> None:
        async for event, _text in feed.stream(("tree",)):
            events.append(event)

    task = asyncio.create_task(consume())
    await asyncio.sleep(0.2)
    feed.close()
    await asyncio.wait_for(task, 1)
    assert events[0] == "tree" and events.count("tree") == 1 and "keepalive" in events
