"""How a command-line process runs: until SIGINT/SIGTERM, and only on ports that are free.

``run_until_signalled(main)`` gives ``main`` an event that the signals set, so that it stops
cleanly; ``ensure_ports_free([(host, port), ...])`` refuses (``PortInUse``, naming the port)
before anything is started, so a port in use costs one line and starts nothing;
``device_groups(count, processes)`` is how a cell's devices are spread over processes (``cell up
--processes``, ``cell compose --processes``).
"""

from __future__ import annotations

import asyncio
import contextlib
import errno
import signal
import socket
from collections.abc import Awaitable, Callable, Iterable

__all__ = ["PortInUse", "device_groups", "ensure_ports_free", "run_until_signalled"]


def device_groups(count: int, processes: int) -> list[list[int]]:
    """The indices of ``count`` devices in consecutive groups of at most ceil(count / processes),
    one group per process (fewer groups when they do not divide evenly); each group shares one
    server, on its first device's port."""
    if count < 1:
        return []
    per = -(-count // max(1, min(processes, count)))
    return [list(range(i, min(i + per, count))) for i in range(0, count, per)]


class PortInUse(OSError):
    """A port a command was to listen on is taken (the message names host and port)."""


async def run_until_signalled(main: Callable[[asyncio.Event], Awaitable[int]]) -> int:
    """Run ``main(stop_event)``; SIGINT/SIGTERM set the event so that main can stop cleanly."""
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    installed = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError, ValueError):
            loop.add_signal_handler(sig, stop.set)
            installed.append(sig)
    try:
        return await main(stop)
    finally:
        for sig in installed:
            loop.remove_signal_handler(sig)


def ensure_ports_free(addresses: Iterable[tuple[str, int]]) -> None:
    """Raise PortInUse for the first ``(host, port)`` another process listens on (port 0: skipped)."""
    for host, port in addresses:
        if not port:
            continue
        family = socket.AF_INET6 if ":" in host else socket.AF_INET
        with socket.socket(family, socket.SOCK_STREAM) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            try:
                probe.bind((host, port))
            except OSError as exc:
                if exc.errno == errno.EADDRINUSE:
                    raise PortInUse(exc.errno, f"port {port} on {host} is in use (choose another with --port, "
                                    "or 0 to let the OS choose)") from None
                raise PortInUse(exc.errno, f"cannot listen on {host}:{port}: {exc.strerror}") from None
