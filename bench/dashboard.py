#!/usr/bin/env python3
"""Benchmark: the dashboard's update latency, from a status change in the tree to the browser's DOM.

A tree of 40 nodes ticks at 100 Hz on the orchestrator's event loop, beside the Dashboard
(aiohttp, same process). On every tick its ``Ticker`` leaf changes status (so the tree topic
changes at 100 Hz and the coalescing works all the time); every 5 to 15 ticks (random) its
``Probe`` leaf flips between SUCCESS and FAILURE (reason ``change N``), and the orchestrator
stamps that tick (``time.time()``). Headless Chromium (Debian's, through Playwright) shows the
page, which draws the tree as its SVG graph (layout, boxes, edges, the running path); a
MutationObserver on the tree records when the Probe's box shows each change
(``performance.timeOrigin + performance.now()``). Both clocks are this machine's wall clock; the
offset between them is measured by round trips into the page and removed.

ui_update_p50_ms / ui_update_p99_ms: status change -> the DOM showing it. Baseline "raw SSE
delivery": status change -> the arrival of the very message that the DOM change came from (the
page's stream handler stamps each tree message before parsing and rendering it): the feed's
sampling and coalescing, SSE and the browser's event dispatch, without JSON parsing and the DOM.
Changes that never reached the page (coalesced away between two pushes) are counted.
tree_render_ms: the page's own script time per tree message (parse, lay out and paint the
graph; the browser's own layout and painting afterwards are not in it).

The picture: the paper's cell served at real time (speed 1.0), the robot moving between two
poses through Robot.MoveTo for the same number of seconds three times - with nobody watching
(the baseline), with the dashboard and the page open showing the schematic only (no cell
files given), and with the rendered picture (pybullet's TinyRenderer in the dashboard's worker
process, from the published joints and axis position). picture_fps: the schematic's redraws
per second while the robot moves (target at least 5), picture_idle_fps: per second while
nothing moves (target 0), picture_ms: the page's cost per redraw; render_fps /
render_idle_fps: rendered frames the page loaded per second, moving and idle; render_ms and
render_cpu_ms: the worker's wall and CPU time per frame; render_cpu_share: the worker's CPU
over the moving seconds (1.0 = one core); main_cpu_share: the CPU of this process (servers,
simulation, module, dashboard) over the same seconds, beside the unwatched run's;
realtime_factor: the robot's simulated seconds per wall second over each run (target: the
spec's speed, 1.0).

Prints a table, then as its LAST line one JSON object (README: Benchmarks).
``--quick`` is a small run (a smoke test, not a measurement).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import os
import random
import shutil
import sys
import time
from collections.abc import AsyncIterator
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from report import emit, figure, pct  # bench/report.py

from opcua_skills.bt import Condition, ForceSuccess, Sequence  # noqa: E402
from opcua_skills.bt.core import FAILURE, SUCCESS, Status  # noqa: E402
from opcua_skills.web import Dashboard  # noqa: E402

TICK_S = 0.01
TARGET_P99_MS = 100.0

PAGE_PROBE = r"""
() => {
  window.__ui = [];
  const now = () => performance.timeOrigin + performance.now();
  const idOf = (status, reason, last) => {
    const m = /change (\d+)/.exec(reason || "");
    if (status === "FAILURE" && m) return Number(m[1]);
    if (status === "SUCCESS" && last) { const p = /^FAILURE\|.*change (\d+)/.exec(last); if (p) return Number(p[1]) + 1; }
    return null;
  };
  let row = null, last = null;
  const seen = () => {
    const t = now();
    if (!row || !row.isConnected) {
      row = [...document.querySelectorAll("#tree .node")].find((r) => r.querySelector(".name").textContent === "Probe") || null;
      if (!row) return;
    }
    const key = row.dataset.status + "|" + row.dataset.reason;
    if (key === last) return;
    const id = idOf(row.dataset.status, row.dataset.reason, last);
    last = key;
    if (id !== null) window.__ui.push([id, t, window.dashboard.treeArrivedAt]);
  };
  new MutationObserver(seen).observe(document.getElementById("tree"),
    { subtree: true, attributes: true, characterData: true, childList: true });
  return true;
}
"""


class Flip(Condition):
    """A leaf whose status the bench sets: SUCCESS, or FAILURE with a given reason."""

    def __init__(self, name: str) -> None:
        super().__init__(name=name)
        self.ok = True
        self.reason = ""

    def check(self) -> Any:
        return self.ok

    def evaluate(self) -> Status:
        if self.ok:
            self.failure_reason = ""
            return SUCCESS
        self.failure_reason = self.reason
        return FAILURE


def bench_tree() -> tuple[Sequence, Flip, Flip]:
    ticker, probe = Flip("Ticker"), Flip("Probe")
    groups = [Sequence(f"Group{g}", [Condition(lambda: True, name=f"Check{g}.{i}") for i in range(8)])
              for g in range(4)]
    root = Sequence("Bench", [ForceSuccess(ticker, name="TickerOk"), *groups, ForceSuccess(probe, name="ProbeOk")])
    return root, ticker, probe


async def clock_offset_ms(page: Any, rounds: int = 15) -> tuple[float, float]:
    """(page clock - Python clock, half the best round trip) in ms."""
    best: tuple[float, float] | None = None
    for _ in range(rounds):
        t0 = time.time()
        p = await page.evaluate("performance.timeOrigin + performance.now()")
        t1 = time.time()
        rtt = (t1 - t0) * 1000
        if best is None or rtt < best[1] * 2:
            best = (p - (t0 + t1) / 2 * 1000, rtt / 2)
    assert best is not None
    return best


async def measure(seconds: float) -> dict[str, Any]:
    from playwright.async_api import async_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("error: no chromium on PATH (Debian: apt-get install -y chromium)")
    tree, ticker, probe = bench_tree()
    stamps: dict[int, float] = {}
    rng = random.Random(8)
    async with Dashboard(None, port=0, title="dashboard bench") as dashboard, async_playwright() as pw:
        dashboard.show(tree)
        args = ["--disable-gpu", "--disable-dev-shm-usage"] + (["--no-sandbox"] if os.geteuid() == 0 else [])
        browser = await pw.chromium.launch(executable_path=chromium, headless=True, args=args)
        page = await (await browser.new_context(bypass_csp=True)).new_page()
        await page.goto(dashboard.url)
        await page.wait_for_selector("#tree .node")
        await page.evaluate(PAGE_PROBE)
        offset_before = await clock_offset_ms(page)

        ticks, n, next_flip = 0, 0, rng.randint(5, 15)
        loop = asyncio.get_running_loop()
        start = loop.time()
        lag_max = 0.0
        while loop.time() - start < seconds:
            ticker.ok = not ticker.ok
            ticker.reason = "" if ticker.ok else "tick"
            flip = ticks == next_flip
            if flip:
                n += 1
                probe.ok = n % 2 == 0
                probe.reason = "" if probe.ok else f"change {n}"
                next_flip = ticks + rng.randint(5, 15)
            tree.tick()
            if flip:
                stamps[n] = time.time() * 1000
            ticks += 1
            deadline = start + ticks * TICK_S
            lag_max = max(lag_max, loop.time() - deadline)
            await asyncio.sleep(max(0.0, deadline - loop.time()))
        wall = loop.time() - start
        await asyncio.sleep(0.3)  # the last changes arrive
        offset_after = await clock_offset_ms(page)
        ui = await page.evaluate("window.__ui")
        updates = await page.evaluate("window.dashboard.treeUpdates")
        tree_ms = await page.evaluate("window.dashboard.treeMs")
        await browser.close()
    offset = (offset_before[0] + offset_after[0]) / 2

    def latencies(rows: list[list[float]], column: int) -> list[float]:
        return [row[column] - offset - stamps[int(row[0])] for row in rows if int(row[0]) in stamps]

    return {"ui": latencies(ui, 1), "sse": latencies(ui, 2), "changes": len(stamps), "ticks": ticks, "wall": wall,
            "tick_hz": ticks / wall, "lag_max_ms": lag_max * 1000, "tree_updates": updates,
            "tree_render_ms": tree_ms / max(updates, 1),
            "offset_ms": offset, "offset_drift_ms": offset_after[0] - offset_before[0],
            "offset_err_ms": max(offset_before[1], offset_after[1]), "nodes": sum(1 for _ in tree.iterate())}


POSES = ({"X": 0.45, "Y": 0.1, "Z": 0.55}, {"X": 0.35, "Y": -0.2, "Z": 0.45})


@contextlib.asynccontextmanager
async def paper_cell() -> AsyncIterator[tuple[Any, list[Any], Any, Any]]:
    """The paper's cell served at real time and a Module on it: (cell, specs, robot server, module)."""
    from opcua_skills.client import Module
    from opcua_skills.demo import CELL_FILE
    from opcua_skills.model import load_cell
    from opcua_skills.server import DeviceServer

    cell, specs = load_cell(CELL_FILE)
    async with contextlib.AsyncExitStack() as stack:
        servers = [await stack.enter_async_context(DeviceServer(spec)) for spec in specs]
        module = await stack.enter_async_context(Module.connect([s.endpoint for s in servers], name="PictureBench"))
        yield cell, specs, next(s for s in servers if s.name == "Robot"), module


async def robot_moves(served: tuple[Any, list[Any], Any, Any], seconds: float, page_for: Any = None,
                      idle_s: float = 3.0, render: bool = False) -> dict[str, float]:
    """Move the robot of the ``served`` cell for ``seconds``; ``page_for(url)`` (if given) opens
    the dashboard's page and returns it; ``render``: the dashboard draws the rendered picture.
    Returns the robot clock's realtime factor and this process's CPU share over the moves, and
    with a page the picture's frames (moving and idle) and their cost."""
    from opcua_skills.bt import Sequence as Seq
    from opcua_skills.web.render import placements

    cell, specs, robot, module = served
    out: dict[str, float] = {}
    picture = placements(cell, specs) if render else None
    dashboard = await Dashboard(module, port=0, picture=picture).start() if page_for is not None else None
    try:
        page = await page_for(dashboard.url) if dashboard is not None else None
        if page is not None:
            await page.wait_for_selector("#picture-img[data-frame]" if render
                                         else '#picture polyline[data-var="Robot.JointPositions"]',
                                         timeout=60_000)
        counter = "window.dashboard.renderFrames" if render else "window.dashboard.pictureFrames"
        frames0 = await page.evaluate(counter) if page is not None else 0
        ms0 = await page.evaluate("window.dashboard.pictureMs || 0") if page is not None else 0.0
        stats0 = dict(dashboard.picture.stats) if dashboard is not None and dashboard.picture else None
        loop = asyncio.get_running_loop()
        sim0, wall0, cpu0, moves = robot.clock.now(), loop.time(), time.process_time(), 0
        while loop.time() - wall0 < seconds:
            pose = POSES[moves % 2]
            await module.run(Seq("Moves", [module.skill("Robot.MoveTo", **pose)]), timeout=60)
            moves += 1
        wall = loop.time() - wall0
        out["realtime_factor"] = (robot.clock.now() - sim0) / wall
        out["main_cpu_share"] = (time.process_time() - cpu0) / wall
        out["moves"] = moves
        if page is not None:
            frames = await page.evaluate(counter) - frames0
            out["picture_fps"] = frames / wall
            if render:
                assert dashboard is not None and dashboard.picture is not None and stats0 is not None
                st = dashboard.picture.stats
                n = max(st["frames"] - stats0["frames"], 1)
                out["render_ms"] = (st["wall_ms"] - stats0["wall_ms"]) / n
                out["render_cpu_ms"] = (st["cpu_ms"] - stats0["cpu_ms"]) / n
                out["render_cpu_share"] = (st["cpu_ms"] - stats0["cpu_ms"]) / 1000 / wall
            else:
                out["picture_ms"] = (await page.evaluate("window.dashboard.pictureMs") - ms0) / max(frames, 1)
            await asyncio.sleep(0.5)
            idle0 = await page.evaluate(counter)
            await asyncio.sleep(idle_s)
            out["picture_idle_fps"] = (await page.evaluate(counter) - idle0) / idle_s
    finally:
        if dashboard is not None:
            await dashboard.stop()
    return out


async def measure_picture(seconds: float, idle_s: float) -> dict[str, Any]:
    from playwright.async_api import async_playwright

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise SystemExit("error: no chromium on PATH (Debian: apt-get install -y chromium)")
    async with paper_cell() as served, async_playwright() as pw:
        baseline = await robot_moves(served, seconds)
        args = ["--disable-gpu", "--disable-dev-shm-usage"] + (["--no-sandbox"] if os.geteuid() == 0 else [])
        browser = await pw.chromium.launch(executable_path=chromium, headless=True, args=args)

        contexts: list[Any] = []

        async def open_page(url: str) -> Any:
            while contexts:  # the previous run's page
                await contexts.pop().close()
            contexts.append(await browser.new_context(viewport={"width": 1366, "height": 768}))
            page = await contexts[-1].new_page()
            await page.goto(url)
            return page

        watched = await robot_moves(served, seconds, open_page, idle_s)
        rendered = await robot_moves(served, seconds, open_page, idle_s, render=True)
        await browser.close()
    return {"baseline": baseline, "watched": watched, "rendered": rendered}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small run for the smoke test")
    parser.add_argument("--seconds", type=float, help="how long the tree ticks (default 30, quick 3)")
    args = parser.parse_args(argv)
    logging.getLogger("aiohttp").setLevel(logging.ERROR)
    seconds = args.seconds or (3.0 if args.quick else 30.0)
    r = asyncio.run(measure(seconds))
    ui, sse = r["ui"], r["sse"]
    print(f"dashboard bench ({'quick' if args.quick else 'full'}): {r['nodes']} nodes ticking at "
          f"{r['tick_hz']:.1f} Hz for {r['wall']:.1f} s ({r['ticks']} ticks, worst tick lag {r['lag_max_ms']:.1f} ms), "
          f"headless Chromium, {os.cpu_count()} CPUs")
    print(f"{'measure':40} {'p50 ms':>8} {'p90 ms':>8} {'p99 ms':>8} {'max ms':>8} {'n':>6}")
    for name, values in (("status change -> DOM (ours)", ui), ("status change -> SSE message (baseline)", sse)):
        print(f"{name:40} {pct(values, 50):8.2f} {pct(values, 90):8.2f} {pct(values, 99):8.2f} "
              f"{max(values, default=float('nan')):8.2f} {len(values):6d}")
    print(f"probe changes {r['changes']}, shown in the DOM {len(ui)} (never shown: {r['changes'] - len(ui)}); "
          f"tree pushes to the page {r['tree_updates']} ({r['tree_updates'] / r['wall']:.1f}/s for "
          f"{r['ticks'] / r['wall']:.0f} changes/s), the page's script {r['tree_render_ms']:.2f} ms per push "
          "(parse, lay out, paint the graph)")
    print(f"clock offset page - python {r['offset_ms']:+.2f} ms (drift {r['offset_drift_ms']:+.2f} ms, "
          f"+/- {r['offset_err_ms']:.2f} ms), removed")
    p99 = pct(ui, 99)
    print(f"ui_update_p99_ms {p99:.1f} (target < {TARGET_P99_MS:g}: {'met' if p99 < TARGET_P99_MS else 'MISSED'})")
    figures = [
        figure("ui_update_p50_ms", pct(ui, 50), "ms", baseline=pct(sse, 50), baseline_name="raw SSE delivery"),
        figure("ui_update_p99_ms", pct(ui, 99), "ms", baseline=pct(sse, 99), baseline_name="raw SSE delivery"),
        figure("tree_render_ms", r["tree_render_ms"], "ms"),
    ]
    pic = asyncio.run(measure_picture(2.0 if args.quick else 20.0, 1.0 if args.quick else 3.0))
    base, watched, rendered = pic["baseline"], pic["watched"], pic["rendered"]
    print(f"picture: the robot moving between two poses at real time, {base['moves']:.0f} moves unwatched, "
          f"{watched['moves']:.0f} watched (schematic), {rendered['moves']:.0f} watched (rendered)")
    print(f"{'measure':44} {'rendered':>10} {'schematic':>10} {'nobody':>10}")
    print(f"{'realtime_factor (target 1.0)':44} {rendered['realtime_factor']:10.3f} {watched['realtime_factor']:10.3f} "
          f"{base['realtime_factor']:10.3f}")
    print(f"{'CPU of this process (servers, sim, dashboard)':44} {rendered['main_cpu_share']:10.2f} "
          f"{watched['main_cpu_share']:10.2f} {base['main_cpu_share']:10.2f}")
    print(f"{'frames/s while moving (>= 5)':44} {rendered['picture_fps']:10.1f} {watched['picture_fps']:10.1f}")
    print(f"{'frames/s while idle (0)':44} {rendered['picture_idle_fps']:10.1f} {watched['picture_idle_fps']:10.1f}")
    print(f"{'cost per frame: page redraw (ms)':44} {'':>10} {watched['picture_ms']:10.2f}")
    print(f"{'cost per frame: worker wall / CPU (ms)':44} {rendered['render_ms']:5.1f}/{rendered['render_cpu_ms']:4.1f}")
    print(f"{'worker CPU while moving (1.0 = one core)':44} {rendered['render_cpu_share']:10.2f}")
    figures += [
        figure("picture_fps", watched["picture_fps"], "1/s", baseline=5.0, baseline_name="target", better="higher"),
        figure("picture_idle_fps", watched["picture_idle_fps"], "1/s", baseline=0.0, baseline_name="target"),
        figure("picture_ms", watched["picture_ms"], "ms"),
        figure("realtime_factor_watched", watched["realtime_factor"], "", baseline=base["realtime_factor"],
               baseline_name="nobody watching", better="higher"),
        figure("render_fps", rendered["picture_fps"], "1/s", baseline=5.0, baseline_name="target", better="higher"),
        figure("render_idle_fps", rendered["picture_idle_fps"], "1/s", baseline=0.0, baseline_name="target"),
        figure("render_ms", rendered["render_ms"], "ms"),
        figure("render_cpu_ms", rendered["render_cpu_ms"], "ms"),
        figure("render_cpu_share", rendered["render_cpu_share"], ""),
        figure("main_cpu_share_rendered", rendered["main_cpu_share"], "", baseline=base["main_cpu_share"],
               baseline_name="nobody watching"),
        figure("realtime_factor_rendered", rendered["realtime_factor"], "", baseline=base["realtime_factor"],
               baseline_name="nobody watching", better="higher"),
    ]
    emit("dashboard", figures)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
