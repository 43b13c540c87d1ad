"""node-opcua as a Machinery client (``conventions.mjs``): the Station found under Objects/Machines
with its MachineIdentification and MachineryItemState, and its Fault alarm followed from the Server
object - raised, acknowledged, cleared, confirmed - with its fields."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import pytest_asyncio
from test_interop_node_opcua import run_script

from opcua_skills.server import DeviceServer

pytestmark = pytest.mark.asyncio(loop_scope="module")

HERE = Path(__file__).resolve().parent


@pytest_asyncio.fixture(loop_scope="module", scope="module")
async def observed(station: DeviceServer) -> dict[str, Any]:
    return await run_script(HERE / "conventions.mjs", station.endpoint, "--device", "Station", "--method", "SetError")


async def test_the_device_is_found_under_machines_with_its_identification(observed: dict[str, Any]) -> None:
    assert observed["machines"] == ["Station"]
    assert observed["identification"] == {"Manufacturer": "opcua-skills", "Model": "TestDouble-1",
                                          "SerialNumber": "TD-0001",
                                          "ProductInstanceUri": "urn:opcua-skills:TestDouble-1:TD-0001"}
    assert observed["item_state"] == "NotExecuting"


async def test_an_alarm_from_the_server_object_is_acknowledged_cleared_and_confirmed(
        observed: dict[str, Any], station: DeviceServer) -> None:
    common = {"SourceName": "Station", "ConditionName": "Fault", "Severity": 700}
    assert observed["raised"] == {**common, "Message": "The station reports an error", "Retain": True,
                                  "Active": True, "Acked": False, "Confirmed": False}
    assert observed["acknowledge"] == "Good"
    assert (observed["acked"]["Active"], observed["acked"]["Acked"]) == (True, True)
    assert observed["cleared"] == {**common, "Message": "The station reports an error (cleared)", "Retain": True,
                                   "Active": False, "Acked": True, "Confirmed": False}
    assert observed["confirm"] == "Good"
    assert (observed["confirmed"]["Confirmed"], observed["confirmed"]["Retain"]) == (True, False)
    assert station.alarms.alarms["Fault"].retain is False
