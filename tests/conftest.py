"""Shared fixtures: real device servers on 127.0.0.1 with OS-chosen ports."""

from __future__ import annotations

import logging
import os
import tempfile
from collections.abc import AsyncIterator
from pathlib import Path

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
