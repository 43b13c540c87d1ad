"""LivePicture: the dashboard's rendered picture of the cell, from the state published over OPC UA.

A worker process (``web/render.py``: pybullet's TinyRenderer, which holds the GIL while it
draws, so never on the event loop's process) holds the placed devices' models. Whenever the
module's monitor reports a change of a variable some device file's ``picture:`` block names,
the latest published values of those variables (the connection's cache: the twin as any OPC UA
client sees it) are sent to the worker and the frame it returns becomes the current one: at
most ``max_fps`` frames a second, one in flight at a time, the last change always drawn, none
while nothing changes. The ``picture`` topic tells the page ``{available, frame, covered, shows,
error, width, height}`` (``shows``: each covered device's variables that drive its model, which
the page prints beside the picture); the page then loads ``GET /api/picture`` (PNG). Devices not
in ``covered`` (no model, or rendering unavailable) keep the page's schematic.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from ..client.module import Module
from ..client.monitor import Change
from .feed import Feed
from .render import Frame, Placement, worker_covered, worker_init, worker_render

__all__ = ["LivePicture"]

log = logging.getLogger(__name__)


class LivePicture:
    """The rendered picture of ``devices`` (placements from the cell file) fed by ``module``."""

    def __init__(self, module: Module, devices: Sequence[Placement], feed: Feed, *, max_fps: float = 10.0,
                 width: int = 480, height: int = 320) -> None:
        self.module = module
        self.feed = feed
        self.min_gap = 1.0 / max_fps
        self.width, self.height = width, height
        present = set(module.devices)
        self.devices = [p for p in devices if p.spec.device in present and (p.spec.picture.joints or p.spec.picture.poses)]
        self.watched = {f"{p.spec.device}.{v}" for p in self.devices for v in p.spec.picture.variables()}
        self.covered: list[str] = []
        self.error: str | None = None
        self.frame = 0
        self.png: bytes | None = None
        self.stats = {"frames": 0, "wall_ms": 0.0, "cpu_ms": 0.0}
        """Frames rendered and their summed cost in the worker (wall and CPU ms)."""
        self._pool: ProcessPoolExecutor | None = None
        self._off: Callable[[], None] | None = None
        self._dirty = False
        self._busy = False
        self._last = 0.0
        self._timer: asyncio.TimerHandle | None = None
        self._task: asyncio.Task[None] | None = None
        feed.topic("picture", self.to_json)

    @property
    def available(self) -> bool:
        return self.png is not None and self.error is None

    def to_json(self) -> dict[str, Any]:
        covered = self.covered if self.available else []
        shows = {p.spec.device: p.spec.picture.variables() for p in self.devices if p.spec.device in covered}
        return {"available": self.available, "frame": self.frame, "covered": covered, "shows": shows,
                "error": self.error, "width": self.width, "height": self.height}

    # -- lifecycle ------------------------------------------------------------------------------

    async def start(self) -> None:
        """Start the worker and draw the first frame (an error leaves the schematic, with a reason)."""
        if not self.devices:
            return
        loop = asyncio.get_running_loop()
        try:
            self._pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=worker_init, initargs=(self.devices, self.width, self.height))
            self.covered, skipped = await loop.run_in_executor(self._pool, worker_covered)
            for device, why in skipped.items():
                log.warning("picture: %s is drawn as a schematic: %s", device, why)
        except Exception as exc:  # noqa: BLE001 - no pybullet, a broken model: the schematic stays
            self._fail(exc)
            return
        self._off = self.module.monitor.listen(self._changed)
        self._dirty = True
        self._kick()

    async def stop(self) -> None:
        if self._off is not None:
            self._off()
            self._off = None
        if self._timer is not None:
            self._timer.cancel()
        if self._task is not None:
            self._task.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await self._task
        pool, self._pool = self._pool, None
        if pool is not None:
            await asyncio.get_running_loop().run_in_executor(None, lambda: pool.shutdown(wait=True, cancel_futures=True))

    # -- drawing --------------------------------------------------------------------------------

    def _fail(self, exc: BaseException) -> None:
        self.error = f"rendering unavailable: {type(exc).__name__}: {exc}"
        log.warning("picture: %s", self.error)
        self.feed.touch("picture")

    def _changed(self, change: Change) -> None:
        if change.kind == "state" and change.key in self.watched:
            self._dirty = True
            self._kick()

    def _values(self) -> dict[str, dict[str, Any]]:
        out: dict[str, dict[str, Any]] = {}
        for placed in self.devices:
            dev = self.module.devices.get(placed.spec.device)
            if dev is None:
                continue
            out[placed.spec.device] = {v: dev.state[v].current for v in placed.spec.picture.variables()
                                       if v in dev.state}
        return out

    def _kick(self) -> None:
        """Draw now if a change waits, no frame is in flight and the last is old enough."""
        if not self._dirty or self._busy or self._pool is None or self.error is not None:
            return
        loop = asyncio.get_running_loop()
        wait = self._last + self.min_gap - loop.time()
        if wait > 0:
            if self._timer is None:
                self._timer = loop.call_later(wait, self._due)
            return
        self._dirty, self._busy, self._last = False, True, loop.time()
        self._task = loop.create_task(self._draw(self._values()), name="dashboard: picture frame")

    def _due(self) -> None:
        self._timer = None
        self._kick()

    async def _draw(self, values: dict[str, dict[str, Any]]) -> None:
        assert self._pool is not None
        try:
            frame: Frame = await asyncio.get_running_loop().run_in_executor(self._pool, worker_render, values)
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # noqa: BLE001 - the worker died: fall back to the schematic
            self._busy = False
            self._fail(exc)
            return
        self.png = frame.png
        self.frame += 1
        self.stats["frames"] += 1
        self.stats["wall_ms"] += frame.wall_ms
        self.stats["cpu_ms"] += frame.cpu_ms
        self._busy = False
        self.feed.touch("picture")
        self._kick()
