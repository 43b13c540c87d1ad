"""ModuleObserver: what the dashboard shows, read from a Module and the tree it runs.

Topics on the :class:`~opcua_skills.web.feed.Feed`:

- ``devices``: every device (state variables, conditions, skills with harmonized state,
  parameters and pre/inv/post with current values, methods), its connection, and for an
  operator panel (a device with ``Waiting``, ``Request``, ``Entry`` and ``Confirm``) the request.
  Touched on every subscribed data change and connection change.
- ``tree``: the shown tree's JSON snapshot (``bt.render.snapshot``), sampled every
  ``sample_s`` seconds; touched only when a status or reason changed.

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

from asyncua import ua

from ..bt.core import FAILURE, IDLE, Action, Node
from ..bt.render import snapshot
from ..client.browse import DeviceHandle, SkillHandle
from ..client.connection import Connection, LinkState
from ..client.module import Module
from ..statemachine import State
from .feed import Feed

__all__ = ["ModuleObserver", "is_panel"]

PANEL_STATE = ("Waiting", "Request", "Entry")


def is_panel(device: DeviceHandle) -> bool:
    """An operator panel: it asks (Request, Waiting) and takes an answer (Entry + Confirm)."""
    return all(v in device.state for v in PANEL_STATE) and "Confirm" in device.methods


def _state_label(code: Any) -> str:
    try:
        return State(int(code)).label
    except (TypeError, ValueError):
        return "unknown"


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
        self._index: dict[Connection, dict[ua.NodeId, tuple[str, str, Any]]] = {}
        self._skill_state: dict[str, str] = {}
        self._off: list[Callable[[], None]] = []  # the connection listeners
        self._topology_off: Callable[[], None] | None = None
        self._sampler: asyncio.Task[None] | None = None
        feed.topic("devices", self.devices_json)
        feed.topic("tree", self.tree_json)

    # -- lifecycle ------------------------------------------------------------------------------

    def start(self) -> None:
        if self.module is not None:
            self._topology_off = self.module.on_topology(self._reindex)
            self._reindex()
        self._sampler = asyncio.get_running_loop().create_task(self._sample(), name="dashboard: tree sampler")

    async def stop(self) -> None:
        if self._topology_off is not None:
            self._topology_off()
            self._topology_off = None
        for off in self._off:
            off()
        self._off.clear()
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

    def _reindex(self) -> None:
        """(Re)build the nodeid index and listen to every connection of the module."""
        assert self.module is not None
        for off in self._off:
            off()
        self._off.clear()
        self._index = {}
        for dev in self.module.devices.values():
            idx = self._index.setdefault(dev.connection, {})
            for vname, info in dev.state.items():
                idx[info.nodeid] = ("state", dev.name, vname)
            for skill in dev.skills.values():
                if skill.state_cur is not None:
                    idx[skill.state_cur] = ("skill", skill.qualified_name, skill)
                    self._skill_state.setdefault(skill.qualified_name, _state_label(skill.cached(skill.state_cur)))
                if skill.failure_reason is not None:
                    idx[skill.failure_reason] = ("reason", skill.qualified_name, skill)
                if skill.last_refusal is not None:
                    idx[skill.last_refusal] = ("refusal", skill.qualified_name, skill)
        for conn, idx in self._index.items():
            self._off.append(conn.on_change(self._listener(idx)))
            self._off.append(conn.on_state(self._link))
        self.feed.touch("devices")

    def _listener(self, idx: dict[ua.NodeId, tuple[str, str, Any]]) -> Callable[[ua.NodeId, Any], None]:
        def changed(nid: ua.NodeId, value: Any) -> None:
            self._changed(idx, nid, value)

        return changed

    def _changed(self, idx: dict[ua.NodeId, tuple[str, str, Any]], nid: ua.NodeId, value: Any) -> None:
        self.feed.touch("devices")
        hit = idx.get(nid)
        if hit is None:
            return
        kind, name, extra = hit
        if kind == "skill":
            new = _state_label(value)
            old = self._skill_state.get(name)
            self._skill_state[name] = new
            if old != new:
                self.feed.add("transition", name, f"{old or '?'} → {new}")
        elif kind in ("reason", "refusal") and isinstance(value, str) and value.strip():
            what = "failed" if kind == "reason" else "refused"
            self.feed.add("failure" if kind == "reason" else "refusal", name, f"{what}: {value.strip()}")
        elif kind == "state" and isinstance(value, bool | str) and not isinstance(value, float):
            if isinstance(value, str) and not value:
                return
            self.feed.add("state", f"{name}.{extra}", repr(value) if isinstance(value, str) else str(value))

    def _link(self, conn: Connection, state: LinkState) -> None:
        self.feed.add("info", conn.name, f"connection {state.name.lower()}")
        self.feed.touch("devices")

    def devices_json(self) -> list[dict[str, Any]]:
        """Every device as JSON (browse's to_json, current values) plus connection and panel."""
        if self.module is None:
            return []
        out = []
        for dev in self.module.devices.values():
            d = dev.to_json()
            d["connected"] = dev.connection.connected
            d["methods"] = [{"name": m.name, "inputs": m.inputs} for m in dev.methods.values()]
            for sj, skill in zip(d["skills"], dev.skills.values(), strict=True):
                sj["failure_reason"] = str(skill.cached(skill.failure_reason) or "").strip()
                sj["last_refusal"] = str(skill.cached(skill.last_refusal) or "").strip()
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
