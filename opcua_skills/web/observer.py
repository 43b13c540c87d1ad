"""ModuleObserver: what the dashboard shows, read from a Module and the tree it runs.

Topics on the :class:`~opcua_skills.web.feed.Feed`:

- ``devices``: every device (state variables, conditions, skills with harmonized state,
  parameters and pre/inv/post with current values, methods), its connection, and for an
  operator panel (a device with ``Waiting``, ``Request``, ``Entry`` and ``Confirm``) the request.
  Touched on every change the module's monitor reports (data and connections).
- ``tree``: the shown tree's JSON snapshot (``bt.render.snapshot``), sampled every
  ``sample_s`` seconds; touched only when a status or reason changed.

The observer reads the module's monitor (``Module.monitor``): no subscription or index of its own.
Log entries: skill transitions (from ``StateCur`` notifications), skill failure reasons and
refusals (``FailureReason``/``LastRefusal``), Boolean and text state changes (errors, emergency
stop, requests), the tree's result and its failing actions with their reasons.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from typing import Any

from ..bt.core import FAILURE, IDLE, Action, Node
from ..bt.render import snapshot
from ..client.browse import SkillHandle
from ..client.module import Module
from ..client.monitor import Change
from .feed import Feed
from .rights import is_panel, method_role

__all__ = ["ModuleObserver"]


class ModuleObserver:
    """Feeds the dashboard from a module (see the module docstring); ``show(tree)`` picks the tree."""

    def __init__(self, module: Module | None, feed: Feed, *, sample_s: float = 0.01) -> None:
        self.module = module
        self.feed = feed
        self.sample_s = sample_s
        self.tree: Node | None = None
        self.tree_changed_at = 0.0
        self._signature: tuple[Any, ...] = ()
        self._previous: dict[int, tuple[Any, str]] = {}
        self._skill_state: dict[str, str] = {}
        self._off: Callable[[], None] | None = None
        self._sampler: asyncio.Task[None] | None = None
        feed.topic("devices", self.devices_json)
        feed.topic("tree", self.tree_json)

    # -- lifecycle ------------------------------------------------------------------------------

    def start(self) -> None:
        if self.module is not None:
            for name, live in self.module.monitor.skills.items():
                self._skill_state[name] = live.state.label if live.state else "unknown"
            self._off = self.module.monitor.listen(self._changed)
            self.feed.touch("devices")
        self._sampler = asyncio.get_running_loop().create_task(self._sample(), name="dashboard: tree sampler")

    async def stop(self) -> None:
        if self._off is not None:
            self._off()
            self._off = None
        if self._sampler is not None:
            self._sampler.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await self._sampler
            self._sampler = None

    def show(self, tree: Node | None) -> None:
        """Show this tree from now on (None: no tree)."""
        self.tree = tree
        self._signature = ()
        self._previous = {}
        if tree is not None:
            self.feed.add("tree", tree.name, "tree shown")
        self._check_tree()

    # -- devices --------------------------------------------------------------------------------

    def _changed(self, change: Change) -> None:
        self.feed.touch("devices")
        kind, name, value = change.kind, change.key, change.value
        if kind == "link":
            self.feed.add("info", change.connection.name, f"connection {value.name.lower()}")
        elif kind == "skill":
            if value is None:
                return  # unknown while the connection is down: the next notification tells
            old = self._skill_state.get(name)
            self._skill_state[name] = value.label
            if old != value.label:
                self.feed.add("transition", name, f"{old or '?'} → {value.label}")
        elif kind in ("reason", "refusal") and isinstance(value, str) and value.strip():
            what = "failed" if kind == "reason" else "refused"
            self.feed.add("failure" if kind == "reason" else "refusal", name, f"{what}: {value.strip()}")
        elif kind == "state" and isinstance(value, bool | str):
            if isinstance(value, str) and not value:
                return
            self.feed.add("state", name, repr(value) if isinstance(value, str) else str(value))

    def devices_json(self) -> list[dict[str, Any]]:
        """Every device as JSON (browse's to_json, current values) plus connection and panel,
        in a fixed order: the module's endpoints as given (a cell file's order), then by name."""
        if self.module is None:
            return []
        order = {ep: i for i, ep in enumerate(self.module.endpoints)}
        devices = sorted(self.module.devices.values(), key=lambda d: (order.get(d.endpoint, len(order)), d.name))
        out = []
        for dev in devices:
            d = dev.to_json()
            d["connected"] = dev.connection.connected
            d["methods"] = [{"name": m.name, "inputs": m.inputs, "role": method_role(dev, m.name).name.lower()}
                            for m in dev.methods.values()]
            values = dev.connection.values
            for sj, skill in zip(d["skills"], dev.skills.values(), strict=True):
                sj["failure_reason"] = str(values.get(skill.nodes.failure_reason) or "").strip()
                sj["last_refusal"] = str(values.get(skill.nodes.last_refusal) or "").strip()
            if is_panel(dev):
                entry = dev.state["Entry"]
                d["panel"] = {
                    "waiting": bool(dev.state["Waiting"].current),
                    "request": str(dev.state["Request"].current or ""),
                    "unit": entry.unit or "",
                    "range": list(entry.range) if entry.range else None,
                    "entry": entry.current,
                }
            out.append(d)
        return out

    def skill(self, name: str) -> SkillHandle:
        """The skill handle ``Device.Skill`` (KeyError with the known names otherwise)."""
        assert self.module is not None
        try:
            return self.module.skills[name]
        except KeyError:
            raise KeyError(f"no skill {name!r}") from None

    # -- tree -----------------------------------------------------------------------------------

    def tree_json(self) -> dict[str, Any]:
        tree = self.tree
        return {
            "name": tree.name if tree is not None else None,
            "status": tree.status.value if tree is not None else None,
            "changed_at": self.tree_changed_at,
            "root": snapshot(tree) if tree is not None else None,
        }

    async def _sample(self) -> None:
        while True:  # also without a page: the log is complete when one opens later
            await asyncio.sleep(self.sample_s)
            if self.tree is not None:
                self._check_tree()

    def _check_tree(self) -> None:
        """Touch the tree topic if any status, halting flag or reason changed; log the news."""
        tree = self.tree
        if tree is None:
            if self._signature != ("none",):
                self._signature = ("none",)
                self.tree_changed_at = time.time()
                self.feed.touch("tree")
            return
        nodes = list(tree.iterate())
        sig = tuple((n.name, n.status, n.is_halting, n.failure_reason) for n in nodes)
        if sig == self._signature:
            return
        self._signature = sig
        self.tree_changed_at = time.time()
        self.feed.touch("tree")
        prev = self._previous
        for n in nodes:
            key = id(n)
            cur = (n.status, n.failure_reason)
            old = prev.get(key)
            prev[key] = cur
            if old == cur or (old is None and n.status is IDLE):
                continue
            if n is tree and n.status is not IDLE:
                why = f": {n.failure_reason}" if n.status is FAILURE and n.failure_reason else ""
                self.feed.add("tree", n.name, f"{n.status.value}{why}")
            elif isinstance(n, Action) and n.status is FAILURE:
                self.feed.add("failure", n.name, n.failure_reason or "failed")
