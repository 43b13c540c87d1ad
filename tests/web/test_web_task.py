"""Stopping and restarting a task from the dashboard: the cell runner's TaskControl behind
``POST /api/task``.

A real Station server, a real Module and ``run_tree`` with a lingering dashboard in secure mode
(aiohttp as the browser): the task fails, an Observer may not restart it, an Operator may - but
not while it runs - and the same tree then runs again in the same process and succeeds; an
Operator stops a running task (halted on the server, the run interrupted) and restarts it.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import aiohttp
import pytest
import pytest_asyncio

from opcua_skills.bt import Blackboard, ReactiveSequence
from opcua_skills.client import Module
from opcua_skills.client.cell import CellRunOptions, run_tree
from opcua_skills.client.control import RestartRefused, TaskControl
from opcua_skills.model import load_device
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer
from opcua_skills.statemachine import State
from opcua_skills.web import Dashboard
from opcua_skills.web.serve import WebOptions

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(30)]


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def station(devices_dir: Path) -> AsyncIterator[DeviceServer]:
    async with DeviceServer(load_device(devices_dir / "station.yaml"), journal=None) as server:
        yield server


async def login(url: str, name: str, password: str) -> aiohttp.ClientSession:
    http = aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True))  # cookies for 127.0.0.1
    async with http.post(url + "api/login", json={"name": name, "password": password}) as r:
        assert r.status == 200
    return http


async def restart(http: aiohttp.ClientSession, url: str, command: str = "restart") -> tuple[int, dict[str, Any]]:
    async with http.post(url + "api/task", json={"command": command}) as r:
        return r.status, await r.json()


async def until(http: aiohttp.ClientSession, url: str, key: str) -> dict[str, Any]:
    """The task topic once ``key`` is true in it."""
    async with asyncio.timeout(10):
        while not (state := await task_state(http, url))[key]:
            await asyncio.sleep(0.02)
    return state


async def task_state(http: aiohttp.ClientSession, url: str) -> dict[str, Any]:
    async with http.get(url + "api/state") as r:
        return dict((await r.json())["task"])


async def test_a_failed_task_is_restarted_by_an_operator_not_an_observer(station: DeviceServer,
                                                                         tmp_path: Path) -> None:
    users = UserStore(tmp_path / "users.json")
    users.add("olga", "observer-pw", Role.OBSERVER)
    users.add("otto", "operator-pw", Role.OPERATOR)
    ready: asyncio.Future[Dashboard] = asyncio.get_running_loop().create_future()
    web = WebOptions(port=0, users=users, linger_s=math.inf, ready=ready.set_result)
    station.state.set("Error", True)  # the first run fails: NoError is false
    async with Module.connect([station.endpoint], name="TaskCell") as module:
        tree = ReactiveSequence("Task", [module.condition("Station.NoError"),
                                         module.skill("Station.Count", Duration=0.3)])
        options = CellRunOptions(live=False, output=None, say=lambda _: None, web=web, timeout=10.0,
                                 adopt=True)  # as `cell run`: the tree runs inside a RideThrough, twice
        run = asyncio.create_task(run_tree(module, tree, Blackboard(), options))
        dashboard = await asyncio.wait_for(ready, 10)
        url = dashboard.url
        olga, otto = await login(url, "olga", "observer-pw"), await login(url, "otto", "operator-pw")
        try:
            state = await until(otto, url, "can_restart")
            assert state["running"] is False and state["runs"] == 1
            assert state["last"]["ok"] is False and "NoError is false" in state["last"]["text"]
            status, body = await restart(olga, url)
            assert status == 403 and "needs an Operator" in body["error"]

            station.state.set("Error", False)  # the cause is put right; the Operator restarts
            counter = station.state["Counter"]
            status, body = await restart(otto, url)
            assert status == 200, body
            await until(otto, url, "running")
            status, body = await restart(otto, url)  # not while it runs
            assert status == 409 and "is running" in body["error"]
            state = await until(otto, url, "can_restart")
            assert state["runs"] == 2 and state["last"]["ok"] is True and state["restarted_by"] == "otto"
            assert station.state["Counter"] == counter + 1  # the same task, in the same process
            log = [(e.kind, e.text, e.user) for e in dashboard.feed.log]
            assert ("action", "restart task (from the current state)", "otto") in log
            assert any(k == "refusal" and "olga (Observer) may not restart the task" in t for k, t, _ in log)
        finally:
            await olga.close()
            await otto.close()
            web.release()
        outcome = await asyncio.wait_for(run, 10)
    assert outcome.ok, outcome.text()


async def test_an_operator_stops_a_running_task_and_restarts_it(station: DeviceServer, tmp_path: Path) -> None:
    users = UserStore(tmp_path / "users.json")
    users.add("otto", "operator-pw", Role.OPERATOR)
    ready: asyncio.Future[Dashboard] = asyncio.get_running_loop().create_future()
    web = WebOptions(port=0, users=users, linger_s=math.inf, ready=ready.set_result)
    station.state.set("Error", False)
    station.state.set("Position", 0.0)
    blackboard = Blackboard({"duration": 30.0})
    async with Module.connect([station.endpoint], name="TaskCell") as module:
        tree = ReactiveSequence("Task", [module.condition("Station.NoError"),
                                         module.skill("Station.Move", Target=40.0, Duration="{duration}")])
        options = CellRunOptions(live=False, output=None, say=lambda _: None, web=web, timeout=20.0)
        run = asyncio.create_task(run_tree(module, tree, blackboard, options))
        dashboard = await asyncio.wait_for(ready, 10)
        url = dashboard.url
        otto = await login(url, "otto", "operator-pw")
        try:
            status, body = await restart(otto, url)
            assert status == 409 and "is running" in body["error"]
            async with asyncio.timeout(10):
                while station.skills["Move"].state is not State.EXECUTE:
                    await asyncio.sleep(0.02)
            status, body = await restart(otto, url, "stop")
            assert status == 200, body
            state = await until(otto, url, "can_restart")
            assert state["last"]["ok"] is False and state["last"]["text"].startswith("stopped by otto: interrupted")
            assert station.skills["Move"].state in (State.IDLE, State.RESETTING)  # halted on the server, reset
            assert station.state["Position"] == 0.0
            status, body = await restart(otto, url, "stop")
            assert status == 409 and "is not running" in body["error"]

            blackboard.set("duration", 0.1)
            status, body = await restart(otto, url)
            assert status == 200, body
            await until(otto, url, "running")
            state = await until(otto, url, "can_restart")
            assert state["runs"] == 2 and state["last"]["ok"] is True and state["stopped_by"] is None
            assert station.state["Position"] == 40.0
            log = [(e.kind, e.text, e.user) for e in dashboard.feed.log]
            assert ("action", "stop task (halt it)", "otto") in log
        finally:
            await otto.close()
            web.release()
        outcome = await asyncio.wait_for(run, 10)
    assert outcome.ok, outcome.text()


async def test_a_restart_is_refused_while_no_runner_offers_one() -> None:
    control = TaskControl("T")
    with pytest.raises(RestartRefused, match="no runner offers"):
        control.request_restart("otto")
    control.started()
    with pytest.raises(RestartRefused, match="is running"):
        control.request_restart("otto")
    control.ended(ok=False, text="FAILURE")
    waiting = asyncio.ensure_future(control.next_restart())
    await asyncio.sleep(0)
    assert control.can_restart
    control.request_restart("otto")
    assert await waiting == "otto" and not control.can_restart
