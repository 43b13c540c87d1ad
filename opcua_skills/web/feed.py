"""Feed: the latest value of each topic, an event log, and coalesced streams to the browsers.

A *topic* (``tree``, ``devices``, ``session`` ...) is a function that builds the current JSON
value; ``feed.touch(topic)`` says it changed. Each client's stream sends a topic at most once
per ``min_interval`` seconds, and always its latest value (intermediate values are dropped, so a
100 Hz tree never floods a page); the value is built once per change, however many clients
listen. Log entries are never dropped: each stream sends every entry it has not sent yet
(the log keeps the last ``log_size``).
"""

from __future__ import annotations

import asyncio
import itertools
import json
import time
from collections import deque
from collections.abc import AsyncIterator, Callable
from dataclasses import asdict, dataclass
from typing import Any

__all__ = ["Feed", "LogEntry"]


@dataclass(frozen=True)
class LogEntry:
    """One line of the event log: wall time (epoch s), kind, source, text, who (for actions)."""

    seq: int
    t: float
    kind: str  # transition | failure | refusal | state | tree | action | info
    source: str
    text: str
    user: str = ""

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


class _Topic:
    def __init__(self, build: Callable[[], Any]) -> None:
        self.build = build
        self.version = 0
        self._cached: tuple[int, str] | None = None

    def payload(self) -> tuple[int, str]:
        """(version, JSON text), built at most once per version."""
        if self._cached is None or self._cached[0] != self.version:
            self._cached = (self.version, json.dumps(self.build(), default=str, separators=(",", ":")))
        return self._cached


class Feed:
    """Topics, the event log and the subscribers' wake-ups (see the module docstring)."""

    def __init__(self, *, min_interval: float = 0.033, log_size: int = 500, keepalive_s: float = 15.0) -> None:
        self.min_interval = min_interval
        self.keepalive_s = keepalive_s
        self.topics: dict[str, _Topic] = {}
        self.log: deque[LogEntry] = deque(maxlen=log_size)
        self._seq = itertools.count(1)
        self._clients: set[asyncio.Event] = set()
        self._closed = False
        self.listeners: list[Callable[[LogEntry], None]] = []

    # -- producers ------------------------------------------------------------------------------

    def topic(self, name: str, build: Callable[[], Any]) -> None:
        """Declare a topic and the function that builds its current value."""
        self.topics[name] = _Topic(build)
        self.touch(name)

    def touch(self, name: str) -> None:
        """The topic's value changed: wake every stream."""
        self.topics[name].version += 1
        self._wake()

    def add(self, kind: str, source: str, text: str, user: str = "") -> LogEntry:
        """Append a log entry and wake every stream."""
        entry = LogEntry(next(self._seq), time.time(), kind, source, text, user)
        self.log.append(entry)
        for fn in list(self.listeners):
            fn(entry)
        self._wake()
        return entry

    def _wake(self) -> None:
        for ev in self._clients:
            ev.set()

    @property
    def clients(self) -> int:
        return len(self._clients)

    def close(self) -> None:
        """End every stream."""
        self._closed = True
        self._wake()

    # -- consumers ------------------------------------------------------------------------------

    async def stream(self, topics: tuple[str, ...] | None = None) -> AsyncIterator[tuple[str, str]]:
        """Yield ``(event, json_text)``: every topic at once, then each change, coalesced; log
        entries as ``("log", [...])``; ``("keepalive", "")`` after ``keepalive_s`` of silence.
        Ends when the feed closes."""
        wake = asyncio.Event()
        wake.set()
        self._clients.add(wake)
        sent: dict[str, int] = {}
        last_seq = 0
        last_sent: dict[str, float] = {}
        timer: asyncio.TimerHandle | None = None
        pending = False

        def fire() -> None:
            nonlocal pending
            pending = False
            wake.set()
        names = tuple(self.topics) if topics is None else topics
        try:
            while not self._closed:
                try:
                    await asyncio.wait_for(wake.wait(), self.keepalive_s)
                except TimeoutError:
                    yield "keepalive", ""  # a quiet stream still finds out when its page has gone
                    continue
                wake.clear()
                if self._closed:
                    break
                now = time.monotonic()
                due: float | None = None
                for name in names:
                    topic = self.topics.get(name)
                    if topic is None or sent.get(name) == topic.version:
                        continue
                    ready_at = last_sent.get(name, 0.0) + self.min_interval
                    if ready_at > now:  # too soon: come back when it is due, with the latest
                        due = ready_at if due is None else min(due, ready_at)
                        continue
                    version, text = topic.payload()
                    sent[name] = version
                    last_sent[name] = now
                    yield name, text
                fresh = [e.to_json() for e in self.log if e.seq > last_seq]
                if fresh:
                    last_seq = fresh[-1]["seq"]
                    yield "log", json.dumps(fresh, separators=(",", ":"))
                if due is not None and not pending:  # one timer at a time; it re-checks every topic
                    pending = True
                    loop = asyncio.get_running_loop()
                    timer = loop.call_at(loop.time() + max(0.0, due - time.monotonic()), fire)
        finally:
            if timer is not None:
                timer.cancel()
            self._clients.discard(wake)
