"""Shared fixtures: real device servers on 127.0.0.1 with OS-chosen ports."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
import tempfile
from collections.abc import AsyncIterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

# Journals, certificates and users of the suite go to one temporary folder (subprocesses inherit it).
os.environ.setdefault("OPCUA_SKILLS_STATE_DIR", tempfile.mkdtemp(prefix="opcua-skills-state-"))

DEVICES = Path(__file__).resolve().parent.parent / "opcua_skills" / "devices"

for _name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common"):
    logging.getLogger(_name).setLevel(logging.ERROR)


@pytest.fixture(scope="session")
def devices_dir() -> Path:
    return DEVICES


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def station() -> AsyncIterator[DeviceServer]:
    """The test-double Station device, one server per test module."""
    async with DeviceServer(load_device(DEVICES / "station.yaml")) as device:
        yield device


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def client(station: DeviceServer) -> AsyncIterator[Client]:
    async with Client(station.endpoint) as c:
        yield c


@dataclass
class BenchRun:
    """What a bench script printed: its stdout, the last line's JSON, and the figures by name."""

    stdout: str
    result: dict[str, Any]
    figures: dict[str, dict[str, Any]]


def run_bench_quick(script: str, *args: str, timeout: float = 50.0) -> BenchRun:
    """Run ``bench/<script> --quick``; assert it succeeded and that its last line has the shape of
    DESIGN section 11 (a table first, then one JSON object naming the bench and its figures)."""
    bench = DEVICES.parent.parent / "bench" / script
    proc = subprocess.run([sys.executable, str(bench), "--quick", *args], cwd=bench.parent.parent,
                          capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) > 1, "a human table comes before the JSON line"
    result = json.loads(lines[-1])
    assert result["bench"] == Path(script).stem
    assert isinstance(result["python"], str) and result["python"].count(".") == 2
    assert isinstance(result["cpus"], int) and result["cpus"] >= 1
    for f in result["figures"]:
        assert set(f) == {"name", "ours", "baseline", "baseline_name", "unit", "better"}
        assert f["better"] in ("lower", "higher")
        assert (f["baseline"] is None) == (f["baseline_name"] is None)
    return BenchRun(proc.stdout, result, {f["name"]: f for f in result["figures"]})


@pytest.fixture(scope="session")
def bench_quick() -> Any:
    """``bench_quick("name.py", *args, timeout=...)``: see ``run_bench_quick``."""
    return run_bench_quick
