"""The per-device journal of skill transitions (issue 7, "nothing lost"): JSON lines, append only.

::

    {"seq": 7, "time": "2026-12-12T09:30:01.250113Z", "device": "Station", "skill": "Move",
     "from": "Idle", "to": "Starting", "transition": "IdleToStarting", "cause": "Start",
     "parameters": {"Target": 10.0, "Duration": 2.0}, "user": "erik"}
    {"seq": 11, ..., "from": "Completing", "to": "Completed", "cause": "StateComplete",
     "result": "Success", "failure_reason": "", "results": {"Reached": 10.0}}
    {"seq": 12, ..., "event": "restarted", "skill": "Move", "state": "Execute",
     "message": "restarted: interrupted Move in Execute"}

``user`` names who commanded a transition: the client's user name in secure mode, "anonymous" in
open mode; transitions the skill makes by itself (StateComplete, Fail) carry none.

Durability: every line is written to the OS at once (one ``write`` per line, no user-space
buffer left behind), so a SIGKILL of the process loses nothing; at every terminal state
(Completed, Stopped, Aborted - a failure ends in Stopped) the file is also ``fsync``'ed, so only
a power loss can cost the non-terminal lines since the last terminal one. The line is written
*before* the state is published, so no client can see a transition the journal does not hold.
A server's skills use ``transition(..., sync=False)`` then ``await commit()`` before publishing.
A lone commit on a fast disk fsyncs at once on the loop: the last fsync took under
``INLINE_FSYNC_S`` (1 ms), no commit is in flight and none ended in the last
``INLINE_QUIET_S`` (1 ms) - handing a fraction of a millisecond to a thread costs about as
much again. Otherwise commits are group commits: the fsync runs in a worker thread, the event
loop serves everyone else meanwhile, and one fsync covers every line written before it started -
many skills ending at once cost a few fsyncs, not one each on the loop. Every fsync is timed, so
a disk that is fast again brings the inline path back.

On open the journal reads its file: the sequence number continues, a line cut short by a crash
is closed with a newline (``opcua-skills journal`` warns about it), and every skill whose last
state was neither Idle nor terminal gets a ``restarted`` line - the device itself always starts
Idle and never resumes a motion. Size: past ``max_bytes`` (default 8 MiB) the file is rotated
after a terminal line to ``journal.jsonl.1`` (``.2``, ... up to ``keep``); the new file starts
with a ``rotated`` line holding every skill's state, so a restart still finds what was interrupted.
One server per device name and state directory: two servers of the same name would share a file.
"""

from __future__ import annotations

import asyncio
import json
import logging
import os
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ..contract import FINAL_STATES

__all__ = ["DEFAULT_KEEP", "DEFAULT_MAX_BYTES", "TERMINAL", "Journal", "JournalLine", "format_line", "read_journal"]

log = logging.getLogger(__name__)

TERMINAL = frozenset(state.label for state in FINAL_STATES)  # by label, as journalled
RESTING = TERMINAL | {"Idle"}
DEFAULT_MAX_BYTES = 8 * 1024 * 1024
DEFAULT_KEEP = 3
_SCALARS = (str, int, float, bool, type(None))
_FIELDS_KEPT = 1024
INLINE_FSYNC_S = 0.001  # an fsync this fast runs on the loop; a slower one moves commits to a thread
INLINE_QUIET_S = 0.001  # a commit this soon after the last one is part of a burst: a group commit


_second: list[Any] = [None, ""]  # the last whole second _now formatted, and its text


def _now() -> str:
    """The time in UTC as ISO 8601 with microseconds and a Z; the date and time of day are
    formatted once a second."""
    t = time.time()
    whole = int(t)
    if whole != _second[0]:
        _second[:] = [whole, datetime.fromtimestamp(whole, UTC).strftime("%Y-%m-%dT%H:%M:%S")]
    return f"{_second[1]}.{int((t - whole) * 1e6):06d}Z"


def _encode_fields(fields: Mapping[str, Any]) -> str:
    """``fields`` as the members of a JSON object, without its braces (as ``json.dumps`` writes them)."""
    return json.dumps(fields, separators=(", ", ": "), allow_nan=True)[1:-1]


def _plain(value: Any) -> Any:
    """A JSON-friendly copy of a parameter or result value (lists, numbers, strings, bools)."""
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return str(value)


@dataclass
class JournalLine:
    """One line of a journal file: its number, the parsed entry, or the raw text if unreadable."""

    number: int
    entry: dict[str, Any] | None
    raw: str


def read_journal(path: str | os.PathLike[str]) -> Iterator[JournalLine]:
    """Every line of a journal file; a line that is not a JSON object has ``entry`` None."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, raw in enumerate(fh, 1):
            text = raw.rstrip("\n")
            if not text.strip():
                continue
            try:
                entry = json.loads(text)
            except ValueError:
                entry = None
            yield JournalLine(number, entry if isinstance(entry, dict) else None, text)


class Journal:
    """Appends one device's skill transitions to ``path`` (see the module docstring)."""

    def __init__(self, path: str | os.PathLike[str], device: str, *, max_bytes: int = DEFAULT_MAX_BYTES,
                 keep: int = DEFAULT_KEEP) -> None:
        self.path = Path(path)
        self.device = device
        self.max_bytes = max_bytes
        self.keep = keep
        self.seq = 0
        self.states: dict[str, str] = {}  # the last state journalled per skill
        self.interrupted: dict[str, str] = {}  # what the previous run left active: skill -> state
        self._fd: int | None = None
        self._synced_seq = 0  # every line up to this one is on the disk
        self._syncing: asyncio.Future[None] | None = None  # the group commit in flight
        self._fields: dict[tuple[Any, ...], str] = {}  # see _transition_fields
        self._last_fsync_s = 0.0  # how long the last fsync took (module docstring: inline or thread)
        self._last_commit = -1.0  # when the last commit ended (time.monotonic)

    # -- lifecycle ---------------------------------------------------------------------------

    def open(self) -> None:
        """Open for appending; recover the sequence and the interrupted skills of the last run."""
        if self._fd is not None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        ends_cleanly = True
        if self.path.exists():
            for line in read_journal(self.path):
                if line.entry is not None:
                    self._replay(line.entry)
            with open(self.path, "rb") as fh:
                fh.seek(0, os.SEEK_END)
                if fh.tell():
                    fh.seek(-1, os.SEEK_END)
                    ends_cleanly = fh.read(1) == b"\n"
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        if not ends_cleanly:  # a line cut short by a crash: close it, keep it for the reader to see
            os.write(self._fd, b"\n")
        self.interrupted = {s: st for s, st in self.states.items() if st not in RESTING}
        self.note("started", pid=os.getpid())
        for skill, state in self.interrupted.items():
            self.note("restarted", skill=skill, state=state, message=f"restarted: interrupted {skill} in {state}")
            self.states[skill] = "Idle"
        self.sync()

    def _replay(self, entry: Mapping[str, Any]) -> None:
        seq = entry.get("seq")
        if isinstance(seq, int):
            self.seq = max(self.seq, seq)
        if entry.get("event") == "rotated" and isinstance(entry.get("states"), dict):
            self.states.update({str(k): str(v) for k, v in entry["states"].items()})
        elif entry.get("event") == "restarted" and entry.get("skill"):
            self.states[str(entry["skill"])] = "Idle"
        elif entry.get("skill") and entry.get("to"):
            self.states[str(entry["skill"])] = str(entry["to"])

    def close(self) -> None:
        """fsync and close (idempotent)."""
        if self._fd is not None:
            self.sync()
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> Journal:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- writing -----------------------------------------------------------------------------

    def transition(self, skill: str, source: str, target: str, cause: str, *, sync: bool = True,
                   **extra: Any) -> None:
        """Journal one transition; ``extra``: parameters (at Start), result, failure_reason, results.

        A terminal line is fsync'ed here, or with ``sync=False`` by the caller's ``await commit()``."""
        self.states[skill] = target
        if self._fd is not None:
            self._write_line(self._transition_fields(skill, source, target, cause, extra))
        if target in TERMINAL and sync:
            self.sync()
            self._rotate_if_full()

    def _transition_fields(self, skill: str, source: str, target: str, cause: str, extra: Mapping[str, Any]) -> str:
        """A transition line's fields (all but seq and time), JSON-encoded once per distinct line
        whose extra fields are all scalars (a user, a result), at most ``_FIELDS_KEPT`` of them."""
        key: tuple[Any, ...] = (skill, source, target, cause)
        for name, value in extra.items():  # a value's type too: 1, 1.0 and True are equal keys, not equal JSON
            if type(value) is dict and all(type(v) in _SCALARS for v in value.values()):
                value = tuple((k, type(v), v) for k, v in value.items())  # parameters or results of scalars
            elif type(value) not in _SCALARS:
                key = ()  # any other value: not kept
                break
            key += (name, type(value), value)
        fields = self._fields.get(key) if key else None
        if fields is None:
            fields = _encode_fields({"device": self.device, "skill": skill, "from": source, "to": target,
                                     "transition": f"{source}To{target}", "cause": cause,
                                     **{k: _plain(v) for k, v in extra.items()}})
            if key:
                if len(self._fields) >= _FIELDS_KEPT:
                    self._fields.clear()
                self._fields[key] = fields
        return fields

    async def commit(self) -> None:
        """Return once every line written so far is on the disk (module docstring: inline while
        the disk is fast, else a group commit).

        A group commit's fsync runs in a worker thread on a duplicate of the file descriptor, so
        closing or rotating the journal meanwhile is safe; an fsync error is raised to every waiter."""
        wanted = self.seq
        if (self._synced_seq < wanted and self._syncing is None and self._last_fsync_s < INLINE_FSYNC_S
                and time.monotonic() - self._last_commit >= INLINE_QUIET_S):
            self.sync()
        while self._synced_seq < wanted and self._fd is not None:
            if self._syncing is None:
                self._syncing = asyncio.ensure_future(self._sync_in_thread(os.dup(self._fd), self.seq))
            await asyncio.shield(self._syncing)
        self._last_commit = time.monotonic()
        self._rotate_if_full()

    async def _sync_in_thread(self, fd: int, upto: int) -> None:
        try:
            self._last_fsync_s = await asyncio.to_thread(_timed_fsync_and_close, fd)
            self._synced_seq = max(self._synced_seq, upto)
        finally:
            self._syncing = None

    def note(self, event: str, **fields: Any) -> None:
        """A line that is not a transition (started, restarted, rotated)."""
        self._append({"event": event, **{k: _plain(v) for k, v in fields.items()}})

    def sync(self) -> None:
        """Force what was written onto the disk, here and now."""
        if self._fd is not None:
            self._last_fsync_s = _timed_fsync(self._fd)
            self._synced_seq = self.seq

    def _rotate_if_full(self) -> None:
        if self.max_bytes and self._syncing is None and self._size() > self.max_bytes:
            self._rotate()

    def _append(self, entry: dict[str, Any]) -> None:
        if self._fd is not None:
            self._write_line(_encode_fields({"device": self.device, **entry}))

    def _write_line(self, fields: str) -> None:
        """One line: its sequence number and time, then ``fields`` (JSON object members), one write."""
        assert self._fd is not None
        self.seq += 1
        os.write(self._fd, f'{{"seq": {self.seq}, "time": "{_now()}", {fields}}}\n'.encode())

    def _size(self) -> int:
        return os.fstat(self._fd).st_size if self._fd is not None else 0

    def _rotate(self) -> None:
        """Shift journal.jsonl -> .1 -> .2 ... (dropping the oldest) and start a new file."""
        assert self._fd is not None
        os.close(self._fd)
        self._fd = None
        for i in range(self.keep - 1, 0, -1):
            older = self.path.with_name(f"{self.path.name}.{i}")
            if older.exists():
                older.replace(self.path.with_name(f"{self.path.name}.{i + 1}"))
        if self.keep > 0:
            self.path.replace(self.path.with_name(f"{self.path.name}.1"))
        else:
            self.path.unlink()
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o600)
        self.note("rotated", states=dict(self.states))
        self.sync()


def _timed_fsync(fd: int) -> float:
    """fsync ``fd``; how long it took, in seconds."""
    started = time.perf_counter()
    os.fsync(fd)
    return time.perf_counter() - started


def _timed_fsync_and_close(fd: int) -> float:
    """``_timed_fsync`` in a worker thread, on a duplicate descriptor it closes."""
    try:
        return _timed_fsync(fd)
    finally:
        os.close(fd)


def format_line(entry: Mapping[str, Any]) -> str:
    """One journal entry as a line of text (``opcua-skills journal``)."""
    head = f"{entry.get('time', '?'):<27} #{entry.get('seq', '?'):<5} "
    if "event" in entry:
        what = entry.get("message") or entry["event"]
        rest = "" if entry.get("message") else " ".join(
            f"{k}={v}" for k, v in entry.items() if k not in ("seq", "time", "device", "event"))
        return head + f"{entry.get('device', '?')}  {what}" + (f"  {rest}" if rest else "")
    by = f" by {entry['user']}" if entry.get("user") else ""
    text = head + f"{entry.get('device', '?')}.{entry.get('skill', '?')}  {entry.get('from')} -> {entry.get('to')}" \
        f"  ({entry.get('cause')}{by})"
    params = entry.get("parameters")
    if params:
        text += "  " + " ".join(f"{k}={v}" for k, v in params.items())
    if "result" in entry:
        text += f"  result {entry['result']}"
        if entry.get("failure_reason"):
            text += f": {entry['failure_reason']}"
    results = entry.get("results")
    if results:
        text += "  " + " ".join(f"{k}={v}" for k, v in results.items())
    return text
