"""An OPC UA-level healthcheck: a session on the server and a read of every device's state variables.

``python -m opcua_skills.containers.health opc.tcp://127.0.0.1:4840/ [--device D ...] [--secure --user U]``
exits 0 and prints each device's state when the server answers; 1 with the reason on one line when
it does not (no connection, session refused, no device, a ``--device`` it does not serve - a
shared server answers for each of its devices -, a state variable unreadable). In secure mode
it connects as application ``health`` (its certificate under the state root) with the user's
password from ``$OPCUA_SKILLS_PASSWORD``.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import sys
from collections.abc import Sequence

from asyncua import Client, ua

from ..security.client import secure_client
from ..security.config import SecurityConfig

__all__ = ["check", "main"]

DEVICE_NAMESPACE = "urn:opcua-skills:"
TYPES_NAMESPACE = "urn:opcua-skills:types"


async def check(endpoint: str, security: SecurityConfig, timeout: float = 4.0,
                expect: Sequence[str] = ()) -> dict[str, dict[str, object]]:
    """Each device's state variables (name -> value) read in one session; raises on any failure,
    and LookupError when a device of ``expect`` is not served there."""
    client = Client(endpoint, timeout=timeout)
    client.name = client.description = "opcua-skills health"
    client.application_uri = "urn:opcua-skills:health"
    client.session_timeout = 60_000  # what our servers grant: asking for asyncua's hour logs a warning on stderr
    if security.secure:
        await secure_client(client, security, name="health")
    async with client:
        namespaces = await client.get_namespace_array()
        candidates = {uri[len(DEVICE_NAMESPACE):]: idx for idx, uri in enumerate(namespaces)
                      if uri.startswith(DEVICE_NAMESPACE) and uri != TYPES_NAMESPACE}
        devices: dict[str, ua.Node] = {}
        for device, idx in candidates.items():  # a shared server's own application namespace holds no device
            state = client.get_node(ua.NodeId(f"{device}.State", idx))
            try:
                await state.read_browse_name()
            except ua.uaerrors.BadNodeIdUnknown:
                continue
            devices[device] = state
        if not devices:
            raise LookupError("the server offers no opcua-skills device")
        missing = [d for d in expect if d not in devices]
        if missing:
            raise LookupError(f"the server does not serve {', '.join(missing)} (it serves {', '.join(devices)})")
        states: dict[str, dict[str, object]] = {}
        for device, state in devices.items():
            variables = await state.get_children()
            names = [(await v.read_browse_name()).Name for v in variables]
            values = await client.read_values(variables) if variables else []
            states[device] = dict(zip(names, values, strict=True))
        return states


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m opcua_skills.containers.health", description=__doc__.split("\n")[0])
    parser.add_argument("endpoint")
    parser.add_argument("--secure", action="store_true")
    parser.add_argument("--user", default="health")
    parser.add_argument("--timeout", type=float, default=4.0)
    parser.add_argument("--device", action="append", default=[], help="a device the server must serve (repeat)")
    args = parser.parse_args(argv)
    security = (SecurityConfig(secure=True, user=args.user, password=os.environ.get("OPCUA_SKILLS_PASSWORD", ""))
                if args.secure else SecurityConfig())
    try:
        states = asyncio.run(asyncio.wait_for(check(args.endpoint, security, args.timeout, args.device), args.timeout * 2))
    except Exception as exc:  # the check's verdict: every failure is "unhealthy", with its reason
        print(f"unhealthy: {args.endpoint}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    for device, state in states.items():
        print(f"{device}: " + ", ".join(f"{k}={v!r}" for k, v in state.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
