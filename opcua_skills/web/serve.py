"""WebOptions: how a command (``demo --web``, ``dashboard``) serves the dashboard beside its module.

``await options.start(module)`` returns a started :class:`Dashboard` (and calls ``ready`` with
it, so that tests learn the URL); ``await options.linger(stop)`` keeps serving after the task
ended, for ``linger_s`` seconds (``math.inf``: until Ctrl-C or SIGTERM, or ``stop``) or until
``release()``.
"""

from __future__ import annotations

import asyncio
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..client.module import Module
from ..process import run_until_signalled
from .auth import Verifier
from .server import Dashboard

__all__ = ["WebOptions", "wait_for_interrupt"]


@dataclass
class WebOptions:
    host: str = "127.0.0.1"
    port: int = 8080
    allow_remote: bool = False
    users: Verifier | None = None
    """Secure mode: check logins with this (e.g. ``security.users.UserStore``); None is open mode."""
    cell: str | Path | None = None
    """The cell file whose device files and places the rendered picture draws (None: the
    page's schematic only)."""
    linger_s: float | None = None
    """Keep serving after the task for this long (``math.inf``: until interrupted); None: stop."""
    ready: Callable[[Dashboard], Any] | None = None
    _released: asyncio.Event = field(default_factory=asyncio.Event, repr=False)

    def release(self) -> None:
        """End ``linger()`` now."""
        self._released.set()

    async def start(self, module: Module) -> Dashboard:
        picture = None
        if self.cell is not None:
            from ..model import load_cell
            from .render import placements

            picture = placements(*load_cell(self.cell))
        dashboard = Dashboard(module, host=self.host, port=self.port, allow_remote=self.allow_remote,
                              users=self.users, picture=picture)
        await dashboard.start()
        if self.ready is not None:
            self.ready(dashboard)
        return dashboard

    async def linger(self, stop: asyncio.Event | None = None) -> None:
        """Keep serving (see the class) until ``linger_s`` passed, ``release()``, or ``stop`` is
        set; without ``stop``, until SIGINT or SIGTERM. A caller that already handles the
        signals (``run_until_signalled``) passes its event: handlers installed here would be
        removed afterwards, leaving the rest of the caller's run without any."""
        if self.linger_s is None or self.linger_s <= 0 or self._released.is_set():
            return
        interrupt = wait_for_interrupt() if stop is None else stop.wait()
        waits = [asyncio.ensure_future(interrupt), asyncio.ensure_future(self._released.wait())]
        try:
            await asyncio.wait(waits, timeout=None if math.isinf(self.linger_s) else self.linger_s,
                               return_when=asyncio.FIRST_COMPLETED)
        finally:
            for w in waits:
                w.cancel()
            await asyncio.gather(*waits, return_exceptions=True)


async def wait_for_interrupt() -> None:
    """Return on SIGINT or SIGTERM (the handlers are removed afterwards)."""

    async def until(stop: asyncio.Event) -> int:
        await stop.wait()
        return 0

    await run_until_signalled(until)
