"""The discovery server forgets a server that stops renewing its registration (OPC UA Part 12:
servers re-register periodically), and a server that renews stays (issue 19, item 6)."""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from opcua_skills.client.discovery import DiscoveryServer, find_endpoints, register_forever
from opcua_skills.model import load_device
from opcua_skills.server import DeviceServer

STATION = Path(__file__).resolve().parents[2] / "opcua_skills" / "devices" / "station.yaml"

pytestmark = [pytest.mark.asyncio(loop_scope="module"), pytest.mark.timeout(60)]


async def wait_listed(lds: DiscoveryServer, endpoint: str, listed: bool, timeout: float) -> None:
    async with asyncio.timeout(timeout):
        while (endpoint in await find_endpoints(lds.endpoint)) is not listed:
            await asyncio.sleep(0.05)


async def test_a_registration_not_renewed_is_forgotten_and_a_renewed_one_stays() -> None:
    async with DiscoveryServer(expiry=1.0) as lds:
        quiet = DeviceServer(load_device(STATION), journal=None)
        renewing = DeviceServer(load_device(STATION).model_copy(update={"device": "Other"}), journal=None)
        await quiet.start()
        await renewing.start()
        tasks = [asyncio.create_task(register_forever(quiet, lds.endpoint, period=3600)),  # registers once
                 asyncio.create_task(register_forever(renewing, lds.endpoint, period=0.2))]
        try:
            await wait_listed(lds, quiet.endpoint, True, 10)
            await wait_listed(lds, renewing.endpoint, True, 10)
            await wait_listed(lds, quiet.endpoint, False, 5)  # past the expiry: forgotten
            await asyncio.sleep(1.5)
            assert renewing.endpoint in await find_endpoints(lds.endpoint)
            assert quiet.endpoint not in await find_endpoints(lds.endpoint)
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            await quiet.stop()
            await renewing.stop()
