#!/usr/bin/env python3
"""orchestrate_01: two device servers, one module orchestrator, a tree of remote skills.

A Fallback tries Station.Move first; a ReactiveSequence guards it with a condition on the
*other* device (Backup.NoError). Backup's Error is set while Station moves: the guard fails,
Station.Move is halted at Station's server, and the Fallback runs Backup.Move instead.
Everything is real OPC UA on 127.0.0.1 (ports from the OS).
"""

from __future__ import annotations

import asyncio
import logging
from pathlib import Path

from opcua_skills.bt import Fallback, ReactiveSequence
from opcua_skills.client import Module
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

STATION = Path(__file__).resolve().parent.parent / "opcua_skills" / "devices" / "station.yaml"


async def main() -> None:
    logging.getLogger("asyncua").setLevel(logging.ERROR)
    station = load_device(STATION)
    backup = load_device(STATION, text=STATION.read_text().replace("device: Station", "device: Backup"))
    async with DeviceServer(station) as s, DeviceServer(backup) as b:
        async with Module.connect([s.endpoint, b.endpoint]) as module:
            tree = Fallback("Deliver", [
                ReactiveSequence("Guarded", [module.condition("Backup.Position < 50"),
                                             module.skill("Station.Move", Target=60.0, Duration=2.0)]),
                module.skill("Backup.Move", Target=20.0, Duration=0.2),
            ])

            async def disturb() -> None:
                await asyncio.sleep(0.5)
                b.state.set("Position", 80.0)  # the guard on the other device turns false

            task = asyncio.create_task(disturb())
            result = await module.run(tree, timeout=10)
            await task
            print(result)
            for entry in result.trace:
                print(entry)


if __name__ == "__main__":
    asyncio.run(main())
