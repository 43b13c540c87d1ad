"""RideThrough: the root of a module's task that rides through device drop-outs and restarts.

``module.run(tree, grace=5.0, adopt=True)`` runs ``RideThrough(module, tree, grace, adopt)``:

- **grace**: when the task fails while a device's connection is lost (its leaf failed on the
  loss, or the planner found no skill while the device was away), the task does not fail: it
  waits, RUNNING, logging "waiting for <Device> to come back", until every lost connection is
  back - then the task is ticked afresh from the current state (a reactive or planned task
  skips what holds, and its leaves adopt the runs the restarted server resumed) - or until a
  device stayed away ``grace`` s: FAILURE "<Device> did not come back within <grace> s: <cause>".
- **adopt**: after the first tick (and after every return from waiting), a skill that is
  running on a device but not by a leaf of any running tree of the module - left by an earlier
  run of the orchestrator, or resumed by a restarted server for a goal that holds by now - is
  halted and reset. Leaves adopt the runs they want themselves (``RemoteSkill``: same
  parameters, no second Start). The halts run as the module's background work
  (``Module.spawn``): ``Module.close()`` awaits them, bounded, and cancels what is left.
"""

from __future__ import annotations

import asyncio
import logging
import time
from typing import Any

from ..bt.clock import wake_later
from ..bt.core import FAILURE, RUNNING, Node, Status
from ..bt.decorators import Decorator
from .remote import ADOPTABLE_STATES, RemoteSkill, halt_and_reset
from .view import ModuleView

__all__ = ["RideThrough"]

log = logging.getLogger(__name__)


class RideThrough(Decorator):
    """See the module docstring."""

    __slots__ = ("module", "grace", "adopt", "_waiting", "_sweep", "_halting_orphans", "_result")

    def __init__(self, module: ModuleView, child: Node, grace: float = 5.0, adopt: bool = True,
                 name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name or child.name, **kw)
        self.module = module
        self.grace = grace
        self.adopt = adopt
        self._waiting = False
        self._sweep = adopt
        self._halting_orphans: set[asyncio.Task[None]] = set()
        self._result: Status | None = None  # the task's end, held until the halts of its orphans are done

    def update(self) -> Status:
        if self._result is not None:
            return RUNNING if self._halting_orphans else self.done(self._result)
        if self._waiting:
            away = self.module.waiting(self.grace)
            if away:
                return RUNNING
            self._waiting = False
            gone = self.module.gone()
            if gone:
                self.failure_reason = "; ".join(
                    f"{self.module.device_names(c)} did not come back within {self.grace:g} s: "
                    f"{c.last_error or 'connection lost'}" for c in gone)
                return self.done(FAILURE)
            log.warning("%s back; the task goes on from the current state",
                        ", ".join(self.module.device_names(c) for c in self.module.connections.values()
                                  if c.connected))
            self.reset_children()
            self._sweep = self.adopt
        s = self.child.tick()
        if self._sweep:
            self._sweep = False
            self._halt_orphans()
        if s is RUNNING:
            return s
        if s is FAILURE and self.grace > 0:
            away = self.module.waiting(self.grace)
            if away:
                self._waiting = True
                for conn, left in away.items():
                    log.warning("waiting for %s to come back (%.1f s left): %s", self.module.device_names(conn),
                                left, self.child.failure_reason)
                    wake_later(self.clock, self.request_tick, left + 0.01)
                return RUNNING
        self.failure_reason = self.child.failure_reason if s is FAILURE else ""
        if self._halting_orphans:
            self._result = s
            return RUNNING
        return self.done(s)

    def clear(self) -> None:
        self._waiting = False
        self._result = None

    def _halt_orphans(self) -> None:
        """Halt and reset the running skills that no running leaf of the module follows."""
        followed = {n.handle.qualified_name for n in self.module.running_nodes()
                    if isinstance(n, RemoteSkill) and n.status is RUNNING}
        for qn, live in self.module.monitor.skills.items():
            conn = live.handle.connection
            if qn in followed or live.state not in ADOPTABLE_STATES or not conn.connected:
                continue
            log.warning("%s: %s, left running by an earlier run and not wanted now: halting it",
                        qn, live.state.label)
            task = self.module.spawn(self._halt_one(qn, conn, live), name=f"halt {qn}")
            self._halting_orphans.add(task)
            task.add_done_callback(self._halting_orphans.discard)

    async def _halt_one(self, qn: str, conn: Any, live: Any) -> None:
        t0 = time.monotonic()
        try:
            await halt_and_reset(conn, live)
        except (ConnectionError, TimeoutError) as exc:
            log.warning("%s: the halt of a skill left running failed: %s", qn, exc or type(exc).__name__)
        else:
            log.info("%s halted and reset in %.2f s", qn, time.monotonic() - t0)
        self.request_tick()
