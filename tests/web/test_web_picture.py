"""The rendered picture of the cell in a real browser: it follows the robot while it moves and
stops changing when nothing moves.

The paper cell's axis and robot (real-time simulation) on their own OPC UA servers, a Module,
the Dashboard given the cell's device files (``picture=``), headless Chromium showing the page.
The picture is drawn from what the servers publish, in the dashboard's worker process.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator
from contextlib import AsyncExitStack
from typing import Any

import aiohttp
import pytest
import pytest_asyncio

from opcua_skills.bt import Sequence
from opcua_skills.client import Module
from opcua_skills.demo import CELL_FILE
from opcua_skills.model import load_cell
from opcua_skills.server import DeviceServer
from opcua_skills.web import Dashboard
from opcua_skills.web.render import placements

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(60)]

SHOWN = ("Axis", "Robot")


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def dashboard() -> AsyncIterator[Dashboard]:
    cell, specs = load_cell(CELL_FILE)
    placed = [p for p in placements(cell, specs) if p.spec.device in SHOWN]
    async with AsyncExitStack() as stack:
        servers = [await stack.enter_async_context(DeviceServer(p.spec)) for p in placed]
        module = await stack.enter_async_context(Module.connect([s.endpoint for s in servers], name="PictureCell"))
        yield await stack.enter_async_context(Dashboard(module, port=0, picture=placed))


@pytest_asyncio.fixture(loop_scope="module")
async def page(browser: Any, dashboard: Dashboard) -> AsyncIterator[Any]:
    context = await browser.new_context(viewport={"width": 1366, "height": 768}, bypass_csp=True)
    p = await context.new_page()
    errors: list[str] = []
    p.on("pageerror", lambda exc: errors.append(str(exc)))
    await p.goto(dashboard.url)
    yield p
    await context.close()
    assert not errors, f"the page raised: {errors}"


async def shown(page: Any) -> int:
    return int(await page.evaluate("window.dashboard.renderFrames"))


async def test_the_picture_follows_the_robot_while_it_moves_and_stops_when_idle(page: Any, dashboard: Dashboard) -> None:
    # the first frame arrives and replaces the schematic of the devices it draws
    await page.wait_for_selector("#picture-img[data-frame]", state="visible", timeout=20_000)
    assert await page.locator('#picture polyline[data-var="Robot.JointPositions"]').count() == 0
    assert await page.locator('#picture [data-var="Axis.Position"]').count() == 0
    assert dashboard.picture is not None and sorted(dashboard.picture.covered) == list(SHOWN)
    before_move = await page.locator("#picture-img").screenshot()
    frames_before = await shown(page)

    module = dashboard.module
    assert module is not None
    loop = asyncio.get_running_loop()
    started = loop.time()
    result = await module.run(Sequence("Move", [module.skill("Robot.MoveTo", X=0.35, Y=-0.3, Z=0.4, Velocity=0.5)]),
                              timeout=30)
    moved_s = loop.time() - started
    assert result.ok, result
    moving_frames = await shown(page) - frames_before
    assert moving_frames >= 3, f"only {moving_frames} new frames while the robot moved for {moved_s:.1f} s"
    await page.wait_for_timeout(600)  # the last published sample is drawn
    after_move = await page.locator("#picture-img").screenshot()
    assert after_move != before_move

    # nothing moves: no new frame, neither rendered nor loaded
    rendered, loaded = dashboard.picture.frame, await shown(page)
    await page.wait_for_timeout(1500)
    assert (dashboard.picture.frame, await shown(page)) == (rendered, loaded)
    assert await page.locator("#picture-img").screenshot() == after_move


async def test_the_picture_is_for_logged_in_viewers_and_absent_until_drawn(tmp_path: Any) -> None:
    from opcua_skills.security.roles import Role
    from opcua_skills.security.users import UserStore

    users = UserStore(tmp_path / "users.json")
    users.add("olga", "observer-pw", Role.OBSERVER)
    async with Dashboard(None, port=0, users=users) as dash, aiohttp.ClientSession(cookie_jar=aiohttp.CookieJar(unsafe=True)) as http:
        async with http.get(dash.url + "api/picture") as r:
            assert r.status == 401  # the cell is not shown to whoever reaches the port
        async with http.post(dash.url + "api/login", json={"name": "olga", "password": "observer-pw"}) as r:
            assert r.status == 200
        async with http.get(dash.url + "api/picture") as r:
            assert r.status == 404 and "no picture" in (await r.json())["error"]
        async with http.get(dash.url + "api/state") as r:
            assert (await r.json())["picture"] == {"available": False, "frame": 0, "covered": [], "error": None}
