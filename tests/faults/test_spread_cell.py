"""A cell spread over hosts (issue 19, item 6): each device in a network namespace of its own,
registered with a discovery server, found through it and orchestrated from a third namespace.

Three namespaces on one bridged LAN stand for three machines: ``opcua-skills serve --register``
of the feeder cell's Feeder in one and Desk in the other, ``opcua-skills discovery`` and the
orchestrator's commands in the third. Only the discovery server's URL crosses over: ``browse
--discovery`` lists both devices at their own hosts' addresses, and ``run --goal feeder.pushed
--discovery`` plans over both and reaches the goal (the operator's count feeds the feeder's Push).
Real processes throughout; skipped, with the reason, where namespaces cannot be made.
"""

from __future__ import annotations

import asyncio
import json
import os
import re
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from fault_rig import Served, transitions
from netns_rig import lan, netns_unavailable

from opcua_skills.server.host import free_port

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(90)]

CELL = Path(__file__).resolve().parents[1] / "fixtures" / "feeder_cell"
HOSTS = ("feeder-host", "desk-host", "orchestrator-host")


@pytest.fixture
def hosts() -> Iterator[dict[str, tuple[str, str]]]:
    reason = netns_unavailable()
    if reason:
        pytest.skip(reason)
    with lan(HOSTS) as net:
        yield net


async def in_namespace(ns: str, *args: str, timeout: float = 40) -> tuple[int, str]:
    """``opcua-skills ARGS`` inside ``ns``; (exit code, stdout + stderr)."""
    proc = await asyncio.create_subprocess_exec(
        "ip", "netns", "exec", ns, sys.executable, "-m", "opcua_skills.cli", *args,
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT, env=dict(os.environ))
    out, _ = await asyncio.wait_for(proc.communicate(), timeout)
    assert proc.returncode is not None
    return proc.returncode, out.decode()


async def start_discovery(ns: str, host: str, port: int) -> asyncio.subprocess.Process:
    proc = await asyncio.create_subprocess_exec(
        "ip", "netns", "exec", ns, sys.executable, "-m", "opcua_skills.cli", "discovery", "--host", host,
        "--port", str(port), stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.DEVNULL, env=dict(os.environ))
    assert proc.stdout is not None
    line = (await asyncio.wait_for(proc.stdout.readline(), 40)).decode()
    assert line.startswith(f"discovery server at opc.tcp://{host}:{port}/"), line
    return proc


async def test_devices_on_two_hosts_found_through_discovery_reach_the_goal_from_a_third(
        hosts: dict[str, tuple[str, str]], tmp_path: Path) -> None:
    (feeder_ns, feeder_ip), (desk_ns, desk_ip), (orc_ns, orc_ip) = (hosts[h] for h in HOSTS)
    lds_url = f"opc.tcp://{orc_ip}:{free_port()}/"  # a fresh namespace has every port free
    feeder = Served(CELL / "feeder.yaml", tmp_path / "feeder", host=feeder_ip, netns=feeder_ns, register=lds_url)
    desk = Served(CELL / "desk.yaml", tmp_path / "desk", host=desk_ip, netns=desk_ns, register=lds_url)
    port = int(lds_url.rsplit(":", 1)[1].strip("/"))
    lds: asyncio.subprocess.Process | None = None
    try:
        # the devices retry their registration until the discovery server is up: all start at once
        lds, *_ = await asyncio.gather(start_discovery(orc_ns, orc_ip, port), feeder.start(), desk.start())
        assert feeder.endpoint.startswith(f"opc.tcp://{feeder_ip}:") and desk.endpoint.startswith(f"opc.tcp://{desk_ip}:")
        found: dict[str, str] = {}
        for _ in range(20):  # a registration follows the device's start by one round trip
            code, out = await in_namespace(orc_ns, "browse", "--discovery", lds_url, "--json")
            # before the first registration: exit 1, "the servers publish no skill devices"
            found = {d["device"]: d["endpoint"] for d in json.loads(out)} if code == 0 else {}
            if len(found) == 2:
                break
            await asyncio.sleep(0.2)
        assert code == 0, out
        assert found == {"Feeder": feeder.endpoint, "Desk": desk.endpoint}
        code, out = await in_namespace(orc_ns, "run", "--goal", "feeder.pushed", "--discovery", lds_url,
                                       "--dataflow", "Desk.AskCount.Position=Feeder.Push.Strokes",
                                       "--operator-value", "4", "--quiet", "--timeout", "30")
        assert code == 0, out
        assert "SUCCESS" in out and "Traceback" not in out, out
    finally:
        if lds is not None and lds.returncode is None:
            lds.terminate()
            await asyncio.wait_for(lds.wait(), 10)
        await feeder.stop()
        await desk.stop()
    pushes = transitions(feeder.journal(), "Push")
    assert ("Push", "Completing", "Completed") in pushes, pushes
    assert any(re.match(r"AskCount", s) and to == "Completed" for s, _, to in transitions(desk.journal())), \
        transitions(desk.journal())
