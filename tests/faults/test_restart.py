"""Faults with real processes (issue 7, item 6): a device killed mid-skill and restarted while the
orchestrator keeps running its tree.

The tree is the retry-with-back-off pattern a plant would use for a device that may reboot:
``Retry(Fallback(Station.Move, ForceFailure(Pause 0.3 s)), 60)`` - the move fails when the link
is lost (within DESIGN section 7's bound of 2 s), the pause keeps the retries from spinning, and
the first retry after the device is back starts the move afresh and completes it.
(``tests/client/test_client_failures.py`` covers a Fallback to a second device and a reconnect
with no tree running.)
"""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from fault_rig import DEVICES, FAILURE_BOUND_S, Served, retrying, transitions

from opcua_skills.client import Module
from opcua_skills.statemachine import State

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(120)]

async def test_device_killed_mid_skill_and_restarted_while_the_orchestrator_runs(tmp_path: Path) -> None:
    served = Served(DEVICES / "station.yaml", tmp_path)
    await served.start()
    try:
        async with Module.connect([served.endpoint]) as module:
            tree = retrying(module, "Station.Move", Target=42.0, Duration=1.5)
            t_run = time.perf_counter()
            run = asyncio.create_task(module.run(tree, timeout=60))
            async with asyncio.timeout(10):
                while module.skills["Station.Move"].state is not State.EXECUTE:
                    await asyncio.sleep(0.01)
            await asyncio.sleep(0.3)
            t_kill = time.perf_counter()
            served.kill()
            await served.wait_dead()
            conn = module.connections[served.endpoint]
            async with asyncio.timeout(FAILURE_BOUND_S + 1):
                while conn.connected:
                    await asyncio.sleep(0.01)
            await asyncio.sleep(1.0)  # the device stays away for a while; the tree keeps retrying
            assert not run.done()
            await served.start()  # the same port and state directory
            result = await run
    finally:
        await served.stop()
    assert result.ok, result
    failures = [e for e in result.trace if e.path.endswith("Station.Move") and e.status == "FAILURE"]
    assert failures and "lost connection" in failures[0].reason
    assert t_run + failures[0].t - t_kill < FAILURE_BOUND_S, failures[0]
    entries = served.journal()
    restarted = [e for e in entries if e.get("event") == "restarted"]
    assert [(e["skill"], e["state"]) for e in restarted] == [("Move", "Execute")]
    after = entries[entries.index(restarted[0]):]
    assert transitions(after, "Move")[-1] == ("Move", "Completing", "Completed")
    completed = [e for e in after if e.get("to") == "Completed"]
    assert completed[-1]["results"] == {"Reached": 42.0}
