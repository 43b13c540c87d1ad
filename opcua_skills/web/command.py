"""``opcua-skills dashboard``: the dashboard of devices served elsewhere, until Ctrl-C.

Connects a Module to the endpoints (and the servers registered with the discovery server,
followed while it runs) and serves the page: devices, skills, the event log and the operator
panel (e.g. beside ``opcua-skills cell run``, whose task waits for an operator on any client).

``--secure``: the page asks for a login checked against the cell's users file (the same users
and roles as the OPC UA servers), and the dashboard connects to the servers in secure mode as
``--user`` (password from ``$OPCUA_SKILLS_PASSWORD``, else asked for); the servers then see
that user's calls, and the dashboard's event log names the person who clicked.
"""

from __future__ import annotations

import asyncio
import sys
from typing import Any

from ..client.module import Module
from .serve import WebOptions, wait_for_interrupt

__all__ = ["check_host", "dashboard_main"]


def check_host(host: str) -> bool:
    """Allow a non-loopback host only because it was asked for; say so on stderr."""
    from .server import is_loopback

    if is_loopback(host):
        return False
    print(f"warning: serving the dashboard on {host}: anyone who can reach this address sees the cell"
          " and, in open mode, can act on it (use secure mode with --users)", file=sys.stderr)
    return True


def dashboard_main(endpoints: list[str], discovery: str | None, web: WebOptions,
                   connection_options: dict[str, Any] | None = None) -> int:
    if not endpoints and not discovery:
        print("error: give --endpoint (repeatable) or --discovery", file=sys.stderr)
        return 2

    async def main() -> int:
        interrupted = asyncio.ensure_future(wait_for_interrupt())  # before anything is printed
        follow = 1.0 if discovery else None
        try:
            async with Module.connect(endpoints, discovery=discovery, follow_discovery=follow,
                                      name="Dashboard", **(connection_options or {})) as module:
                dashboard = await web.start(module)
                try:
                    print(f"dashboard at {dashboard.url} for {', '.join(sorted(module.devices))}; Ctrl-C stops",
                          flush=True)
                    await interrupted
                finally:
                    await dashboard.stop()
        finally:
            interrupted.cancel()
        print("stopped", flush=True)
        return 0

    try:
        return asyncio.run(main())
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
