"""Endpoint URLs as a user gives them: checked before any wait, and kept in an endpoints file.

``check_endpoint(url)`` accepts ``opc.tcp://host:port/`` (path optional) and raises ValueError
saying what is expected otherwise. An endpoints file is what ``cell up`` writes and ``cell run``,
``plan``, ``run``, ``browse`` and ``dashboard`` read (``--endpoints-file``): one URL a line, ``#``
comments (the first names the cell, the second the process that serves it).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from urllib.parse import urlsplit

__all__ = ["check_endpoint", "endpoints_file_owner", "read_endpoints_file", "write_endpoints_file"]


def check_endpoint(url: str) -> str:
    """``url`` if it is an ``opc.tcp://host:port/`` endpoint; ValueError naming it otherwise."""
    expected = f"endpoint {url!r}: expected opc.tcp://host:port/"
    try:
        parts = urlsplit(url)
        port = parts.port
    except ValueError:
        raise ValueError(expected) from None
    if parts.scheme != "opc.tcp" or not parts.hostname or port is None:
        raise ValueError(expected)
    return url


def read_endpoints_file(path: str | os.PathLike[str]) -> list[str]:
    """The endpoints in ``path``; OSError or ValueError (``file:line: reason``) when it is unusable."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"{path}: cannot read: {exc.strerror}") from None
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        try:
            out.append(check_endpoint(line))
        except ValueError as exc:
            raise ValueError(f"{path}:{number}: {exc}") from None
    if not out:
        raise ValueError(f"{path}: no endpoints in it")
    return out


def write_endpoints_file(path: str | os.PathLike[str], cell: str, endpoints: Iterable[str]) -> None:
    """Write ``endpoints`` as this process's (atomically: readers never see half a file)."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(f"# cell {cell}\n# pid {os.getpid()}\n" + "".join(f"{e}\n" for e in endpoints),
                   encoding="utf-8")
    tmp.replace(target)


def endpoints_file_owner(path: str | os.PathLike[str]) -> int | None:
    """The pid of the live process that wrote ``path`` (None: no file, or its writer is gone)."""
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError:
        return None
    for line in lines:
        if line.startswith("# pid "):
            try:
                pid = int(line[6:])
                os.kill(pid, 0)
            except (ValueError, ProcessLookupError):
                return None
            except PermissionError:
                return pid
            return pid
    return None
