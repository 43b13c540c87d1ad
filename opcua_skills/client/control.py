"""TaskControl: whether a task runs, and a person's requests to stop it or run it again.

The cell runner owns one per task: it says when a run starts and ends, halts the run when
:attr:`TaskControl.stop_requested` is set (the run then ends *interrupted*), and between runs
waits for a restart with :meth:`TaskControl.next_restart` (that is when a restart is *offered*).
Whoever offers the control to a person (the dashboard) asks :meth:`request_stop` (refused while
the task does not run) or :meth:`request_restart` (refused while it runs or while no runner
waits), both with :class:`RestartRefused`::

    control = TaskControl("PaperModule")
    control.started()
    ...                                   # the run
    control.ended(ok=False, text="FAILURE: ...")
    user = await control.next_restart()   # returns once someone asked (request_restart(user))

A restart runs the same tree again from the current state: what already holds is not redone.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["RestartRefused", "TaskControl"]


class RestartRefused(Exception):
    """The task cannot be stopped or restarted now (the message says why)."""


@dataclass
class _End:
    ok: bool
    text: str
    t: float


class TaskControl:
    """The run/restart state of one task, shared by its runner and the page (module docstring)."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.running = False
        self.runs = 0
        self.last: _End | None = None
        self.restarted_by: str | None = None
        self.stopped_by: str | None = None
        self.stop_requested = asyncio.Event()
        self._waiter: asyncio.Future[str] | None = None
        self._listeners: list[Callable[[], None]] = []

    # -- the runner ---------------------------------------------------------------------------

    def started(self) -> None:
        self.running = True
        self.runs += 1
        self.stop_requested.clear()
        self.stopped_by = None
        self._changed()

    def ended(self, ok: bool, text: str) -> None:
        self.running = False
        self.last = _End(ok, text, time.time())
        self._changed()

    async def next_restart(self) -> str:
        """Offer a restart until someone asks for one; returns who asked."""
        waiter = self._waiter = asyncio.get_running_loop().create_future()
        self._changed()
        try:
            return await waiter
        finally:
            self._waiter = None
            self._changed()

    # -- the person ---------------------------------------------------------------------------

    @property
    def can_restart(self) -> bool:
        return not self.running and self._waiter is not None and not self._waiter.done()

    def request_stop(self, user: str) -> None:
        """Ask the runner to halt the running task (RestartRefused if it does not run)."""
        if not self.running:
            raise RestartRefused(f"{self.name} is not running")
        if self.stop_requested.is_set():
            raise RestartRefused(f"{self.name} is stopping already (asked by {self.stopped_by})")
        self.stopped_by = user
        self.stop_requested.set()
        self._changed()

    def request_restart(self, user: str) -> None:
        """Ask the waiting runner to run the task again (RestartRefused if it cannot now)."""
        if self.running:
            raise RestartRefused(f"{self.name} is running: stop it or let it end first")
        if not self.can_restart:
            raise RestartRefused(f"{self.name}: no runner offers a restart now")
        assert self._waiter is not None
        self.restarted_by = user
        self._waiter.set_result(user)

    # -- who shows it -------------------------------------------------------------------------

    def listen(self, fn: Callable[[], None]) -> Callable[[], None]:
        """Call ``fn()`` after every change; returns a function that removes it."""
        self._listeners.append(fn)
        return lambda: self._listeners.remove(fn) if fn in self._listeners else None

    def _changed(self) -> None:
        for fn in list(self._listeners):
            fn()

    def to_json(self) -> dict[str, Any]:
        last = self.last
        return {"name": self.name, "running": self.running, "runs": self.runs, "can_restart": self.can_restart,
                "restarted_by": self.restarted_by, "stopping": self.stop_requested.is_set(),
                "stopped_by": self.stopped_by,
                "last": None if last is None else {"ok": last.ok, "text": last.text, "t": last.t}}
