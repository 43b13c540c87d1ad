"""``opcua-skills run --groot2 PORT --btlog FILE``: Groot2 attaches to a running orchestrator.

A Station is served in process; ``run`` runs in a subprocess a tree of remote skills (a 2 s Move),
and a client written from BehaviorTree.CPP's ``groot2_protocol.h`` asks it for the tree and the
statuses while it runs; afterwards the ``.btlog`` holds the run for Groot2's replay.
"""

from __future__ import annotations

import asyncio
import os
import random
import struct
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import zmq
import zmq.asyncio

from opcua_skills.server import DeviceServer
from opcua_skills.server.host import free_port

ROOT = Path(__file__).resolve().parents[2]
TREE = """<root BTCPP_format="4" main_tree_to_execute="Main">
  <BehaviorTree ID="Main">
    <Sequence name="Task">
      <Station.Move Target="42.0" Duration="2.0"/>
      <Station.Count/>
    </Sequence>
  </BehaviorTree>
</root>
"""


async def groot2_request(port: int, kind: str) -> list[bytes]:
    ctx = zmq.asyncio.Context()
    sock = ctx.socket(zmq.REQ)
    sock.setsockopt(zmq.LINGER, 0)
    sock.connect(f"tcp://127.0.0.1:{port}")
    try:
        uid = random.getrandbits(32)
        await sock.send_multipart([struct.pack("<BBI", 2, ord(kind), uid)])
        reply: list[bytes] = await asyncio.wait_for(sock.recv_multipart(), 5)
        assert struct.unpack_from("<BBI", reply[0]) == (2, ord(kind), uid)
        return reply[1:]
    finally:
        sock.close()
        ctx.term()


@pytest.mark.timeout(90)
async def test_groot2_sees_the_live_tree_of_remote_skills_and_the_run_is_recorded(
        station: DeviceServer, tmp_path: Path) -> None:
    (tmp_path / "task.xml").write_text(TREE)
    port = free_port()
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills", "run", str(tmp_path / "task.xml"), "--endpoint", station.endpoint,
        "--quiet", "--groot2", str(port), "--btlog", str(tmp_path / "run.btlog"), cwd=tmp_path,
        env=dict(os.environ), stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    try:
        assert proc.stdout is not None
        async with asyncio.timeout(30):
            while b"Groot2 can attach" not in (line := await proc.stdout.readline()):
                assert line, (await proc.stderr.read()).decode() if proc.stderr else "run ended"
        assert f"server port {port}".encode() in line
        (xml,) = await groot2_request(port, "T")
        names = [e.tag for e in ET.fromstring(xml).iter()]
        assert "Station.Move" in names and "Station.Count" in names
        running = False
        for _ in range(40):
            (status,) = await groot2_request(port, "S")
            codes = [struct.unpack_from("<HB", status, i)[1] for i in range(0, len(status), 3)]
            running = running or 1 in codes  # RUNNING, while the Move runs on the server
            if running:
                break
            await asyncio.sleep(0.05)
        assert running
        out, err = await asyncio.wait_for(proc.communicate(), 60)
        assert proc.returncode == 0, err.decode()
        assert b"SUCCESS" in out
    finally:
        if proc.returncode is None:
            proc.kill()
            await proc.wait()
    log = (tmp_path / "run.btlog").read_bytes()
    assert log.startswith(b"BTCPP4-FileLogger2")
    assert b"Station.Move" in log


def test_groot2_options_are_checked_before_anything_starts(tmp_path: Path) -> None:
    import subprocess

    done = subprocess.run([sys.executable, "-m", "opcua_skills", "run", "t.xml", "--endpoint",
                           "opc.tcp://127.0.0.1:9/", "--btlog", "run.log"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=30)
    assert done.returncode == 2 and "must end in .btlog" in done.stderr and "Traceback" not in done.stderr


PROJECT = """<?xml version="1.0" encoding="UTF-8"?>
<root BTCPP_format="4" main_tree_to_execute="Main">
  <include path="trees/park.xml"/>
  <BehaviorTree ID="Main">
    <Sequence>
      <Script code="target := 17.5"/>
      <SubTree ID="Park" _autoremap="true"/>
      <Station.Count _skipIf="target &lt; 0"/>
    </Sequence>
  </BehaviorTree>
  <TreeNodesModel>
    <Action ID="Station.Move">
      <input_port name="Target" type="double"/>
      <input_port name="Duration" type="double"/>
    </Action>
    <Action ID="Station.Count"/>
  </TreeNodesModel>
</root>
"""
PARK = """<root BTCPP_format="4">
  <BehaviorTree ID="Park">
    <Station.Move Target="{target}" Duration="0.1"/>
  </BehaviorTree>
</root>
"""


@pytest.mark.timeout(60)
async def test_run_executes_a_groot2_project_with_includes_scripts_and_models(
        station: DeviceServer, tmp_path: Path) -> None:
    (tmp_path / "trees").mkdir()
    (tmp_path / "project.xml").write_text(PROJECT)
    (tmp_path / "trees" / "park.xml").write_text(PARK)
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "opcua_skills", "run", str(tmp_path / "project.xml"), "--endpoint", station.endpoint,
        "--quiet", cwd=tmp_path, env=dict(os.environ), stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.PIPE)
    out, err = await asyncio.wait_for(proc.communicate(), 50)
    assert proc.returncode == 0, (out + err).decode()
    assert b"SUCCESS" in out
    assert station.state.values["Position"] == 17.5
