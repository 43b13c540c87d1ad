"""The orchestrator side of the partition test, run inside its own network namespace.

``python partition_orchestrator.py ENDPOINT``: connects a Module to the Station at ENDPOINT, runs
``retrying(Station.Move)`` and prints JSON lines with ``time.monotonic()`` stamps (one clock for
every namespace of the host): ``connected``, ``state`` (every state of Station.Move it sees),
``link`` (connection state changes) and finally ``result`` with the trace in absolute times.
"""

from __future__ import annotations

import asyncio
import json
import logging
import sys
import time
from typing import Any

from fault_rig import retrying

from opcua_skills.client import Module


def say(event: str, **fields: Any) -> None:
    print(json.dumps({"event": event, "t": time.monotonic(), **fields}), flush=True)


async def main(endpoint: str, duration: float) -> int:
    async with Module.connect([endpoint], connect_timeout=20) as module:
        say("connected")
        module.connections[endpoint].on_state(lambda _conn, state: say("link", state=state.value))
        handle = module.skills["Station.Move"]

        async def watch() -> None:
            last = None
            while True:
                state = handle.state
                if state is not last:
                    say("state", state=None if state is None else state.label)
                    last = state
                await asyncio.sleep(0.005)

        watcher = asyncio.create_task(watch())
        t0 = time.monotonic()
        result = await module.run(retrying(module, "Station.Move", Target=42.0, Duration=duration), timeout=60)
        watcher.cancel()
        say("result", ok=result.ok, status=result.status.name, reason=result.failure_reason,
            trace=[[t0 + e.t, e.path, e.status, e.reason] for e in result.trace])
        return 0 if result.ok else 1


if __name__ == "__main__":
    logging.basicConfig(level=logging.CRITICAL)
    sys.exit(asyncio.run(main(sys.argv[1], float(sys.argv[2]) if len(sys.argv) > 2 else 2.0)))
