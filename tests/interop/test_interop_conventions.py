"""node-opcua as a Machinery client (``conventions.mjs``): the Station found under Objects/Machines
with its MachineIdentification and MachineryItemState, a run of its Count skill read back by
HistoryRead of events, and its Fault alarm followed from the Server object - raised,
acknowledged, cleared by the Station's Reset, confirmed - with its fields."""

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
    return await run_script(HERE / "conventions.mjs", station.endpoint, "--device", "Station", "--method", "SetError",
                            "--reset", "Reset", "--skill", "Count")


async def test_the_device_is_found_under_machines_with_its_identification(observed: dict[str, Any]) -> None:
    assert observed["machines"] == ["Station"]
    assert observed["identification"] == {"Manufacturer": "opcua-skills", "Model": "TestDouble-1",
                                          "SerialNumber": "TD-0001",
                                          "ProductInstanceUri": "urn:opcua-skills:TestDouble-1:TD-0001"}
    assert observed["item_state"] == "NotExecuting"


async def test_past_transitions_of_a_skill_are_read_by_history_read_of_events(observed: dict[str, Any]) -> None:
    assert "error" not in observed, observed.get("error")
    run = [("Idle", "Starting"), ("Starting", "Execute"), ("Execute", "Completing"), ("Completing", "Completed"),
           ("Completed", "Resetting"), ("Resetting", "Idle")]
    for where in ("history_skill", "history_server"):
        history = observed[where]
        assert history["status"] == "Good", where
        rows = [r for r in history["rows"] if r["SourceName"] == "Station.Count"]
        assert [(r["FromState"], r["ToState"]) for r in rows][-len(run):] == run, (where, rows)
        assert all(r["Transition"] == f"{r['FromState']}To{r['ToState']}" and r["EventId"] for r in rows)
        assert "(Start by anonymous)" in rows[-len(run)]["Message"]  # who commanded it
        times = [r["Time"] for r in rows]
        assert times == sorted(times)
    assert len({r["EventId"] for r in observed["history_skill"]["rows"]}) == len(observed["history_skill"]["rows"])


async def test_an_alarm_from_the_server_object_is_acknowledged_cleared_after_reset_and_confirmed(
        observed: dict[str, Any], station: DeviceServer) -> None:
    common = {"SourceName": "Station", "ConditionName": "Fault", "Severity": 700}
    assert observed["raised"] == {**common, "Message": "The station reports an error", "Retain": True,
                                  "Active": True, "Acked": False, "Confirmed": False}
    assert observed["acknowledge"] == "Good"
    assert (observed["acked"]["Active"], observed["acked"]["Acked"]) == (True, True)
    assert observed["reset"] == "Good"  # the Station's Reset method, not the test switch, clears it
    assert observed["cleared"] == {**common, "Message": "The station reports an error (cleared)", "Retain": True,
                                   "Active": False, "Acked": True, "Confirmed": False}
    assert observed["confirm"] == "Good"
    assert (observed["confirmed"]["Confirmed"], observed["confirmed"]["Retain"]) == (True, False)
    assert station.alarms.alarms["Fault"].retain is False
    assert observed["not_alarms"] == 0  # a skill ran meanwhile: its transition events are no AlarmConditionType
