"""The dashboard in a real browser, beside the demo's module (accelerated): headless Chromium.

Two runs of the paper's cell with ``DemoOptions(web=...)``: the operator answers on the page (an
out-of-range value first, refused with the server's reason) and the axis moves to the answer,
read back over OPC UA; then, in secure mode (secure servers, an operator logged in on the
page), the emergency stop button stops the running move. Then the login of an observer who
sees and an operator who acts, and the cell runner's own dashboard, where an Operator restarts
a failed task. The tree is checked as the graph it is drawn as (boxes, edges, the running path,
collapse and expand).
"""

from __future__ import annotations

import asyncio
import math
import re
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio

from opcua_skills.bt import Blackboard, Sequence
from opcua_skills.client import Module
from opcua_skills.client.cell import CellRunOptions, run_tree
from opcua_skills.demo import DemoOptions, DemoSummary, run_demo
from opcua_skills.model import load_device
from opcua_skills.security.config import SecurityConfig
from opcua_skills.security.roles import Role
from opcua_skills.security.users import UserStore
from opcua_skills.server import DeviceServer
from opcua_skills.web import Dashboard
from opcua_skills.web.serve import WebOptions

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(90)]


class DemoRun:
    """run_demo in the background with the dashboard; the test talks to both."""

    def __init__(self, tmp: Path, **kw: Any) -> None:
        self.ready: asyncio.Future[Dashboard] = asyncio.get_running_loop().create_future()
        self.web = WebOptions(port=0, linger_s=60.0, ready=self.ready.set_result)
        self.lines: list[str] = []
        options = DemoOptions(output=tmp, live=False, print=self.lines.append, web=self.web, **kw)
        self.task: asyncio.Task[DemoSummary] = asyncio.create_task(run_demo(options))

    async def dashboard(self) -> Dashboard:
        done, _ = await asyncio.wait({self.ready, self.task}, timeout=60, return_when=asyncio.FIRST_COMPLETED)
        if self.task in done:
            raise AssertionError(f"the demo ended before serving: {self.task.result()!r}\n" + "\n".join(self.lines))
        assert self.ready in done, "the dashboard did not start within 60 s"
        return self.ready.result()

    async def finish(self) -> DemoSummary:
        self.web.release()
        return await asyncio.wait_for(self.task, 30)


async def read_state(dashboard: Dashboard, device: str, var: str) -> Any:
    """A device's state variable read over OPC UA: a Read request to its server (secure or open,
    on the dashboard's connection), not the subscription cache."""
    assert dashboard.module is not None
    dev = dashboard.module.devices[device]
    return await dev.connection.read(dev.state[var].nodeid)


@pytest_asyncio.fixture(loop_scope="module")
async def page(browser: Any) -> AsyncIterator[Any]:
    context = await browser.new_context(viewport={"width": 1400, "height": 1000}, bypass_csp=True)  # the page keeps its CSP; this lets the tests evaluate expressions
    p = await context.new_page()
    errors: list[str] = []
    p.on("pageerror", lambda exc: errors.append(str(exc)))
    yield p
    await context.close()
    assert not errors, f"the page raised: {errors}"


async def until_text_says_where_it_rests(page: Any, dashboard: Dashboard, timeout: float = 5.0) -> None:
    """The alarm's text names the axis position the server has now, to 1 mm (in real time the
    carriage still settles after Stopped, and the text follows it)."""
    text, position = "", math.nan
    try:
        async with asyncio.timeout(timeout):
            while True:
                text = await page.text_content("#alarm-text") or ""
                position = await read_state(dashboard, "Axis", "Position")
                said = re.search(r"Axis\.MoveAbsolute stopped at ([-0-9.e]+) m", text)
                if said and abs(float(said.group(1)) - position) <= 0.001:
                    return
                await asyncio.sleep(0.05)
    except TimeoutError:
        raise AssertionError(f"the alarm says {text!r}; the axis is at {position} m") from None


async def skill_state(page: Any, skill: str) -> str:
    return str(await page.text_content(f'[data-skill-state="{skill}"]'))


async def check_the_graph(page: Any) -> None:
    """The tree is an SVG graph: a box per shown node, an edge to each from its parent, the
    running path emphasised from the root down, names from the skills' descriptions with the
    internal name on hover; a subtree closes and opens with a click (or Enter)."""
    assert await page.locator("#tree svg[role=tree]").count() == 1
    shown = await page.locator("#tree .node").count()
    assert shown >= 8 and await page.locator("#tree .edge").count() == shown - 1
    root = page.locator("#tree .node").first
    assert "path" in (await root.get_attribute("class") or "")
    assert await page.locator("#tree .edge.path").count() >= 3
    leaf = page.locator('#tree .node.path[data-name="HMI.GetAxisPosition"][data-kind=Action]')
    assert (await leaf.locator("text.name").text_content() or "").lower().startswith("ask the operator")
    assert "HMI.GetAxisPosition (HMI.GetAxisPosition, Action)" in (await leaf.locator("title").text_content() or "")
    box, seen = await page.locator("#tree").bounding_box(), await leaf.bounding_box()
    assert box["x"] <= seen["x"] and seen["x"] + seen["width"] <= box["x"] + box["width"] + 1  # kept in sight
    assert box["y"] <= seen["y"] and seen["y"] + seen["height"] <= box["y"] + box["height"] + 1
    # a finished subtree starts collapsed and opens; the running one closes and opens again
    closed = page.locator('#tree .node.parent[data-open="false"]').first
    key = await closed.get_attribute("data-key")
    await closed.click()
    opened = page.locator(f'#tree .node[data-key="{key}"]')
    assert await opened.get_attribute("data-open") == "true"
    assert await page.locator("#tree .node").count() > shown
    await opened.click()
    assert await page.locator("#tree .node").count() == shown
    running = page.locator('#tree .node.parent.path[data-open="true"]').last
    key = await running.get_attribute("data-key")
    await running.focus()
    await page.keyboard.press("Enter")
    assert await page.locator(f'#tree .node[data-key="{key}"]').get_attribute("data-open") == "false"
    leaf = '#tree .node.path[data-name="HMI.GetAxisPosition"][data-kind=Action]'
    assert await page.locator(leaf).count() == 0
    await page.keyboard.press("Enter")
    await page.wait_for_selector(leaf, timeout=2_000)


LAYOUTS = [(1366, 768), (768, 1024)]
"""The sizes the operator view is laid out for: a laptop and a tablet held upright."""


async def check_the_operator_layouts(browser: Any, url: str, artifacts: Path) -> None:
    """At each size, in the operator view, while the operator is asked: the request (its value
    field and Confirm) and the axis position it is about are on the first screen, beside the
    picture; the tree panel is there too, wide enough to read (at least 700 px), and no two
    panels overlap."""
    for width, height in LAYOUTS:
        context = await browser.new_context(viewport={"width": width, "height": height}, bypass_csp=True)
        p = await context.new_page()
        await p.add_init_script("localStorage.setItem('opcua-skills.view.local', 'operator')")
        await p.goto(url)
        await p.wait_for_selector("#request", state="visible", timeout=10_000)
        await p.wait_for_selector("#picture-img[data-frame]", timeout=20_000)
        await p.wait_for_selector('[data-value="Axis.Position"]', timeout=5_000)
        await p.wait_for_selector("#tree .node.path", timeout=10_000)
        assert await p.get_attribute("body", "data-view") == "operator"
        for sel in ("#req-value", "#req-confirm", '[data-value="Axis.Position"]', "#picture-img", "#now"):
            b = await p.locator(sel).bounding_box()
            assert b is not None and b["width"] > 0, f"{sel} is not shown at {width}x{height}"
            assert 0 <= b["x"] and b["x"] + b["width"] <= width and 0 <= b["y"] and b["y"] + b["height"] <= height, \
                f"{sel} is outside the first screen at {width}x{height}: {b}"
        assert (await p.text_content('[data-value="Axis.Position"]') or "").endswith(" m")
        tree = await p.locator(".tree-panel").bounding_box()
        assert tree is not None and tree["width"] >= 700 and tree["y"] < height, f"tree panel at {width}x{height}: {tree}"
        panels = [await p.locator(s).bounding_box() for s in ("#request", ".task-panel", ".picture-panel",
                                                               ".alarms-panel", ".tree-panel")]
        for i, a in enumerate(panels):
            for b in panels[i + 1:]:
                assert a is not None and b is not None
                apart = (a["x"] + a["width"] <= b["x"] or b["x"] + b["width"] <= a["x"]
                         or a["y"] + a["height"] <= b["y"] or b["y"] + b["height"] <= a["y"])
                assert apart, f"panels overlap at {width}x{height}: {a} {b}"
        assert await p.evaluate("document.documentElement.scrollWidth") <= width  # no sideways scrolling
        await p.screenshot(path=str(artifacts / f"dashboard-operator-{width}x{height}.png"))
        await context.close()


async def test_operator_answers_on_the_page_and_the_axis_moves_there(page: Any, browser: Any, tmp_path: Path,
                                                                     artifacts: Path) -> None:
    run = DemoRun(tmp_path, fault=True)
    dashboard = await run.dashboard()
    await page.goto(dashboard.url)
    # the page shows the tree, the four devices and a live link - an empty page fails here
    await page.wait_for_selector("#tree .node", timeout=10_000)
    await page.wait_for_function("document.querySelectorAll('#devices .device').length === 4", timeout=10_000)
    assert await page.locator("#tree .node").count() >= 10
    assert await page.text_content("#link") == "live"
    assert await page.text_content("#title") == "PaperModule"

    # the HMI asks: the request shows as a form with unit and range, the HMI skill on the running path
    await page.wait_for_selector("#request", state="visible", timeout=20_000)
    assert "axis target position" in (await page.text_content("#req-prompt") or "").lower()
    assert await page.text_content("#req-unit") == "m"
    assert await page.text_content("#req-range") == "allowed 0 to 1 m"
    await page.wait_for_selector('#tree .node.path[data-status="RUNNING"][data-name="HMI.GetAxisPosition"]',
                                 timeout=5_000)
    await check_the_graph(page)
    assert await skill_state(page, "HMI.GetAxisPosition") == "Execute"
    updates_before = await page.evaluate("window.dashboard.treeUpdates")
    await page.wait_for_selector("#picture-img[data-frame]", timeout=20_000)  # the rendered picture of the cell
    frames_before = await page.evaluate("window.dashboard.renderFrames")
    await check_the_operator_layouts(browser, dashboard.url, artifacts)

    # out of range: the HMI server refuses, the page says why, the request keeps waiting
    await page.fill("#req-value", "1.5")
    await page.click("#req-confirm")
    await page.wait_for_function("document.getElementById('req-error').textContent.includes('BadOutOfRange')",
                                 timeout=5_000)
    assert "allowed 0 to 1 m" in (await page.text_content("#req-error") or "")
    assert await page.is_visible("#request")
    assert await read_state(dashboard, "HMI", "Waiting") is True

    # a good answer: through OPC UA (Entry + Confirm), the tree runs the move, the axis gets there
    await page.fill("#req-value", "0.45")
    await page.click("#req-confirm")
    await page.wait_for_selector("#request", state="hidden", timeout=5_000)
    await page.wait_for_selector('#tree .node.path[data-name="Axis.MoveAbsolute"]', timeout=15_000)
    await page.wait_for_function("document.querySelector('#tree .node').dataset.status === 'SUCCESS'",
                                 timeout=40_000)
    assert await page.evaluate("window.dashboard.treeUpdates") > updates_before + 5
    # the picture followed the published axis and joints; a finished run shows no red, says it is done
    assert await page.evaluate("window.dashboard.renderFrames") >= frames_before + 2  # the moves are accelerated: a few frames (the rate is measured in bench/dashboard.py)
    assert await page.locator('#tree .node[data-shown="FAILURE"]').count() == 0
    assert await page.locator("#tree .node.path, #tree .edge.path").count() == 0  # nothing runs any more
    assert (await page.text_content("#now") or "").startswith("done: the task succeeded")
    # the Axis server's DriveFault alarm latched: cleared by the Reset, kept until acknowledged on
    # the banner, which acknowledges and confirms the OPC UA condition (no longer retained)
    assert (await page.text_content("#alarm-text") or "").startswith("Drive fault on Axis")
    assert "(cleared)" in (await page.text_content("#alarm-time") or "")
    await page.click("#alarm-ack")
    await page.wait_for_selector("#alarm-banner", state="hidden", timeout=5_000)
    assert "acknowledged by local" in await page.inner_text("#alarms")
    assert "DriveFault (800)" in await page.inner_text("#alarms")
    assert dashboard.module is not None and dashboard.module.alarms.find("Axis.DriveFault") is None
    assert abs(await read_state(dashboard, "Axis", "Position") - 0.45) <= 0.001
    await page.wait_for_function("document.querySelector('[data-device=Axis] td[data-var=Position]')"
                                 ".textContent.startsWith('0.45')", timeout=5_000)

    # the event log: the refusal, the answer attributed to the user, transitions, the fault
    log = await page.inner_text("#log")
    assert "answer 1.5 m refused: BadOutOfRange" in log
    assert "answered 0.45 m\tlocal" in log
    assert "Axis.MoveAbsolute" in log and "Execute → Completing" in log
    assert "Axis.ErrorText" in log  # the injected drive fault
    assert "state\tAxis.Error\tTrue" in log and "state\tAxis.Error\tFalse" in log  # the fault, then Reset
    assert "is not allowed in state" not in log  # no routine Halt of a skill that had ended (or was ending)
    await page.screenshot(path=str(artifacts / "dashboard.png"), full_page=True)
    summary = await run.finish()
    assert summary.ok, summary.text()
    assert abs(float(summary.final["axis position"].split()[0]) - 0.45) <= 0.001
    assert summary.faults_injected == 1 and summary.faults_recovered == 1  # halfway to the operator's answer


async def login(page: Any, name: str, password: str) -> None:
    if await page.is_visible("#logout"):
        await page.click("#logout")
    await page.wait_for_selector("#login", state="visible", timeout=5_000)
    await page.fill("#login-name", name)
    await page.fill("#login-password", password)
    await page.click("#login-form button[type=submit]")
    await page.wait_for_function(f"document.getElementById('who').textContent.startsWith('{name} (')", timeout=10_000)


async def test_after_estop_release_the_same_task_resumes_and_ends_at_the_operators_target(
        page: Any, browser: Any, tmp_path: Path, artifacts: Path) -> None:
    """In secure mode end to end (secure OPC UA servers, the page's login against their users
    file): an Observer, on a page of her own, presses E-STOP during the move and may not
    release; the Operator releases; the task waits for that, acknowledges, moves on to the
    operator's target and succeeds."""
    users = UserStore(SecurityConfig().users_path)
    users.add("otto", "operator-pw", Role.OPERATOR)
    users.add("olga", "observer-pw", Role.OBSERVER)
    run = DemoRun(tmp_path, fault=False, secure=True, realtime=True)  # the move lasts (about 2 s) while she presses
    run.web.users = users
    dashboard = await run.dashboard()
    observer_context = await browser.new_context(viewport={"width": 1366, "height": 768}, bypass_csp=True)
    observer = await observer_context.new_page()
    await observer.goto(dashboard.url)
    await login(observer, "olga", "observer-pw")
    await page.goto(dashboard.url)
    await login(page, "otto", "operator-pw")
    assert await page.get_attribute("body", "data-view") == "operator"  # an operator's first view
    await page.wait_for_selector("#request", state="visible", timeout=20_000)
    assert await observer.is_disabled("#req-confirm")
    await page.fill("#req-value", "0.9")
    await page.click("#req-confirm")
    await observer.wait_for_function("document.getElementById('now').textContent.includes('Axis.MoveAbsolute')",
                                     timeout=15_000)
    await observer.wait_for_function(  # moving, not only ticked: the E-STOP is to stop it
        "document.querySelector('[data-skill-state=\"Axis.MoveAbsolute\"]')?.textContent === 'Execute'", timeout=10_000)
    assert await observer.is_disabled("#release") and await observer.is_disabled("#ack")
    await observer.click("#estop")  # an Observer may stop
    await observer.wait_for_function("document.getElementById('safety-state').textContent.includes('EMERGENCY STOP')",
                                     timeout=5_000)
    assert await read_state(dashboard, "Safety", "EmergencyStop") is True
    # the latched alarm says what, where and when; the task waits instead of failing
    await observer.wait_for_selector("#alarm-banner", state="visible", timeout=5_000)
    assert (await observer.text_content("#alarm-text") or "").startswith("Emergency stop pressed on Safety")
    await observer.wait_for_function("document.getElementById('alarm-text').textContent"
                                     ".includes('Axis.MoveAbsolute stopped at')", timeout=5_000)  # once it stopped
    assert await observer.is_disabled("#alarm-ack")  # an Observer does not acknowledge
    assert await observer.is_disabled("#release")  # her role, though the state would allow it
    await page.wait_for_function("document.getElementById('now').textContent"
                                 ".includes('waiting for: release the emergency stop')", timeout=10_000)
    await page.wait_for_selector('.node[data-shown="WAITING"]', timeout=5_000)
    assert await page.evaluate("document.querySelector('#tree .node').dataset.status") == "RUNNING"
    stopped_at = await read_state(dashboard, "Axis", "Position")
    assert stopped_at < 0.89, f"the axis went on to {stopped_at}"
    await until_text_says_where_it_rests(page, dashboard)
    await observer.screenshot(path=str(artifacts / "dashboard-estop.png"))
    await observer_context.close()

    # the Operator releases: the task goes on by itself, from where it stopped
    assert await page.is_disabled("#ack")  # only once released
    await page.wait_for_selector("#release:not([disabled])", timeout=5_000)
    await page.click("#release")
    await page.wait_for_function("document.querySelector('#tree .node').dataset.status === 'SUCCESS'",
                                 timeout=40_000)
    assert abs(await read_state(dashboard, "Axis", "Position") - 0.9) <= 0.001
    assert await read_state(dashboard, "Safety", "Acknowledged") is True
    assert await page.is_disabled("#release") and await page.is_disabled("#ack")
    assert (await page.text_content("#now") or "").startswith("done: the task succeeded")
    assert await page.locator('#tree .node[data-shown="FAILURE"]').count() == 0  # no red after success
    # the alarm stays (cleared) until the Operator acknowledges it on the banner
    assert await page.is_visible("#alarm-banner")
    await page.click("#alarm-ack")
    await page.wait_for_selector("#alarm-banner", state="hidden", timeout=5_000)
    assert "acknowledged by otto" in (await page.inner_text("#alarms"))
    await page.click("#view")  # the engineering view has the log
    log = await page.inner_text("#log")
    assert "TriggerEmergencyStop()\tolga" in log and "ReleaseEmergencyStop()\totto" in log
    assert "olga (Observer) may not" not in log  # the page never offered her what she may not do
    assert "is not allowed in state" not in log  # the stop ended the move: the orchestrator sent no Halt
    summary = await run.finish()
    assert summary.ok, summary.text()
    assert abs(float(summary.final["axis position"].split()[0]) - 0.9) <= 0.001


async def test_secure_mode_roles_and_a_view_kept_per_user(page: Any, station: DeviceServer, tmp_path: Path) -> None:
    users = UserStore(tmp_path / "users.json")
    users.add("olga", "observer-pw", Role.OBSERVER)
    users.add("otto", "operator-pw", Role.OPERATOR)
    users.add("erin", "engineer-pw", Role.ENGINEER)
    async with Module.connect([station.endpoint], name="SecureCell") as module, \
            Dashboard(module, port=0, users=users) as dashboard:
        await page.goto(dashboard.url)
        await page.wait_for_selector("#login", state="visible", timeout=5_000)
        assert await page.locator("#devices .device").count() == 0  # nothing is shown before a login
        await page.fill("#login-name", "olga")
        await page.fill("#login-password", "wrong")
        await page.click("#login-form button[type=submit]")
        await page.wait_for_function("document.getElementById('login-error').textContent.includes('wrong')")
        await login(page, "olga", "observer-pw")
        assert await page.text_content("#who") == "olga (observer)"
        await page.click("#view")  # to the engineering view, kept for olga
        await page.wait_for_selector("#devices .device", timeout=5_000)
        assert await page.is_disabled('button[data-command="Reset"][data-skill="Station.Move"]')
        # the server refuses an observer's action even when the page is bypassed
        status = await page.evaluate("""fetch('/api/skill', {method: 'POST', headers: {'Content-Type':
            'application/json'}, body: JSON.stringify({skill: 'Station.Move', command: 'Reset'})}).then(r => r.status)""")
        assert status == 403
        await login(page, "otto", "operator-pw")
        assert await page.get_attribute("body", "data-view") == "operator"  # otto's own view
        await page.click("#view")
        button = 'button[data-command="Reset"][data-skill="Station.Move"]'
        await page.wait_for_selector(button + ":not([disabled])", timeout=5_000)
        await page.click(button)  # Reset in Idle: refused by the server, attributed to otto
        await page.wait_for_function("document.getElementById('log').innerText.includes('Reset refused')")
        log = await page.inner_text("#log")
        assert "otto logged in as Operator" in log and "Reset refused: BadInvalidState" in log
        assert "olga (Observer) may not act" in log
        assert await page.is_disabled('button[type=submit][data-form-method="SetError"]')  # an Engineer's
        await login(page, "erin", "engineer-pw")
        assert await page.get_attribute("body", "data-view") == "engineering"
        # a device method with an input, from its form: Station.SetError(true)
        await page.fill('form[data-form-method="SetError"] input[name="Error"]', "true")
        await page.click('button[type=submit][data-form-method="SetError"]')
        async with asyncio.timeout(5):
            while module.devices["Station"].state["Error"].current is not True:
                await asyncio.sleep(0.02)
        await page.fill('form[data-form-method="SetError"] input[name="Error"]', "false")
        await page.click('button[type=submit][data-form-method="SetError"]')
        await page.wait_for_function("document.getElementById('log').innerText.includes('SetError(False)')")
        await page.reload()  # the view is kept across a reload
        await page.wait_for_function("document.getElementById('who').textContent === 'erin (engineer)'")
        assert await page.get_attribute("body", "data-view") == "engineering"
        await login(page, "olga", "observer-pw")
        assert await page.get_attribute("body", "data-view") == "engineering"  # as olga left it


async def test_a_task_that_timed_out_says_so_instead_of_idle(page: Any, tmp_path: Path) -> None:
    run = DemoRun(tmp_path, fault=False, timeout=3.0)  # nobody answers the request
    dashboard = await run.dashboard()
    await page.goto(dashboard.url)
    await page.wait_for_selector("#request", state="visible", timeout=20_000)
    await page.wait_for_function("document.getElementById('now').textContent.includes('timed out after 3 s')",
                                 timeout=30_000)
    assert (await page.text_content("#now") or "").startswith("ended at ")
    assert await page.get_attribute("#now", "class") == "now bad"
    summary = await run.finish()
    assert summary.outcome == "FAILURE" and "timed out" in summary.failure_reason



@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def hmi(devices_dir: Path) -> AsyncIterator[DeviceServer]:
    async with DeviceServer(load_device(devices_dir / "hmi.yaml"), journal=None) as server:
        yield server


async def test_an_operator_restarts_a_failed_task_on_the_page_and_it_succeeds(
        page: Any, station: DeviceServer, hmi: DeviceServer, tmp_path: Path) -> None:
    """The cell runner's own dashboard (``run_tree``, as ``cell run --web``): the operator
    declines the request, the task fails (red for that failure only). An Observer may not
    restart it (the button is disabled, the server answers 403); the Operator restarts it on the
    page, in the same process, is asked again, and the answer reaches the next skill."""
    users = UserStore(tmp_path / "users.json")
    users.add("otto", "operator-pw", Role.OPERATOR)
    users.add("olga", "observer-pw", Role.OBSERVER)
    ready: asyncio.Future[Dashboard] = asyncio.get_running_loop().create_future()
    web = WebOptions(port=0, users=users, linger_s=math.inf, ready=ready.set_result)
    async with Module.connect([station.endpoint, hmi.endpoint], name="RestartCell") as module:
        tree = Sequence("Task", [module.skill("HMI.GetAxisPosition", Position="{target}"),
                                 module.skill("Station.Move", Target="{target}", Duration=0.1)])
        options = CellRunOptions(live=False, output=None, say=lambda _: None, web=web, timeout=30.0)
        run = asyncio.create_task(run_tree(module, tree, Blackboard({"target": -1.0}), options))
        dashboard = await asyncio.wait_for(ready, 10)
        await page.goto(dashboard.url)
        await login(page, "otto", "operator-pw")
        await page.wait_for_selector("#request", state="visible", timeout=10_000)
        assert await page.is_disabled("#task-restart") and not await page.is_disabled("#task-stop")  # it runs
        await page.click("#req-cancel")
        await page.wait_for_selector("#task-restart:not([disabled])", timeout=10_000)
        assert await page.is_disabled("#task-stop")
        assert (await page.text_content("#now") or "").startswith("failed at ")
        assert await page.locator('#tree .node[data-shown="FAILURE"]').count() >= 1  # the failure that ended it
        assert await page.text_content("#task-restart") == "Restart task"

        await login(page, "olga", "observer-pw")
        await page.wait_for_selector("#task-restart", state="visible", timeout=5_000)
        assert await page.is_disabled("#task-restart")
        status = await page.evaluate("""fetch('/api/task', {method: 'POST', headers: {'Content-Type':
            'application/json'}, body: JSON.stringify({command: 'restart'})}).then(r => r.status)""")
        assert status == 403

        await login(page, "otto", "operator-pw")
        await page.wait_for_selector("#task-restart:not([disabled])", timeout=5_000)
        await page.click("#task-restart")
        await page.wait_for_selector("#request", state="visible", timeout=10_000)
        assert await page.is_disabled("#task-restart")
        await page.fill("#req-value", "0.5")
        await page.click("#req-confirm")
        await page.wait_for_function("document.querySelector('#tree .node').dataset.status === 'SUCCESS'",
                                     timeout=10_000)
        assert await page.locator('#tree .node[data-shown="FAILURE"]').count() == 0  # no red after success
        assert await page.text_content("#task-runs") == "run 2, restarted by otto"
        await page.wait_for_selector("#task-restart:not([disabled])", timeout=5_000)
        assert await page.text_content("#task-restart") == "Run the task again"
        assert station.state["Position"] == 0.5  # the answer of the restarted run
        await page.click("#view")
        log = await page.inner_text("#log")
        assert "restart task (from the current state)\totto" in log and "olga (Observer) may not restart the task" in log
        web.release()
        outcome = await asyncio.wait_for(run, 10)
    assert outcome.ok, outcome.text()
