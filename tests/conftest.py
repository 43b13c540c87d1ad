"""Shared fixtures: real device servers on 127.0.0.1 with OS-chosen ports."""

from __future__ import annotations

import fcntl
import json
import logging
import os
import subprocess
import sys
import tempfile
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from asyncua import Client

from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

# Journals, certificates and users of the suite go to one temporary folder (subprocesses inherit it),
# one per parallel worker (pytest -n): two workers serving a device of the same name must never
# write, or read back, each other's journal.
_WORKER = os.environ.get("PYTEST_XDIST_WORKER")
if _WORKER or "OPCUA_SKILLS_STATE_DIR" not in os.environ:
    os.environ["OPCUA_SKILLS_STATE_DIR"] = tempfile.mkdtemp(prefix=f"opcua-skills-state-{_WORKER or 'main'}-")

DEVICES = Path(__file__).resolve().parent.parent / "opcua_skills" / "devices"

for _name in ("asyncua", "asyncua.server", "asyncua.client", "asyncua.common"):
    logging.getLogger(_name).setLevel(logging.ERROR)


# In a parallel run every test holds a shared lock on one file while it runs and an ``exclusive``
# test holds it alone: a test that saturates the machine or measures a time bound runs by itself.
if "OPCUA_SKILLS_TEST_LOCK" not in os.environ:
    os.environ["OPCUA_SKILLS_TEST_LOCK"] = tempfile.mkstemp(prefix="opcua-skills-tests-", suffix=".lock")[1]


@pytest.hookimpl(hookwrapper=True, tryfirst=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """Outside the test's timeout: waiting for the machine is not the test's time."""
    if _WORKER is None:
        yield
        return
    exclusive = item.get_closest_marker("exclusive") is not None
    with open(os.environ["OPCUA_SKILLS_TEST_LOCK"], "rb") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        yield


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
