"""The four device files load, name their drivers, and carry the paper's predicates."""

from __future__ import annotations

import pytest
from sim_rig import DEVICES

from opcua_skills.drivers.base import DeviceState, load_driver
from opcua_skills.model import load_device

PREDICATES = {
    "axis": {"TargetSet": "axis.target_set", "AtTarget": "axis.at_target", "NoError": "axis.no_error",
             "PoweredOn": "axis.powered"},
    "robot": {"AtTarget": "robot.at_target", "Reachable": "robot.reachable"},
    "hmi": {"AxisTargetKnown": "axis.target_set"},
    "safety": {"SafetyOk": "safety.ok"},
}


@pytest.mark.parametrize("name", sorted(PREDICATES))
def test_device_file_loads_and_its_driver_covers_it(name: str) -> None:
    spec = load_device(DEVICES / f"{name}.yaml")
    for condition, predicate in PREDICATES[name].items():
        assert spec.predicate(condition) == predicate
    for skill in spec.skills.values():
        for cname in [*skill.pre, *skill.inv, *skill.post]:
            assert cname in spec.conditions
    for var in spec.state.values():
        if var.type == "Double" and var.unit is None:
            pytest.fail(f"{name}: a Double state variable without a unit")
    assert spec.identification.model and spec.identification.serial_number
    driver = load_driver(spec.driver)(spec, DeviceState(spec), None)
    assert list(driver.missing_functions()) == []


def test_the_paper_example_fits_together() -> None:
    axis = load_device(DEVICES / "axis.yaml")
    hmi = load_device(DEVICES / "hmi.yaml")
    move = axis.skills["MoveAbsolute"]
    assert [axis.predicate(c) for c in move.pre] == ["axis.target_set"]
    assert {axis.predicate(c) for c in move.inv} == {"axis.no_error", "axis.powered"}
    # the precondition is achieved by the HMI skill, the invariant by Reset and PowerOn
    assert "axis.target_set" in {hmi.predicate(c) for c in hmi.skills["GetAxisPosition"].post}
    achievers = {axis.predicate(c): s for s, sk in axis.skills.items() for c in sk.post}
    assert achievers["axis.no_error"] == "Reset" and achievers["axis.powered"] == "PowerOn"
    target = move.parameters["Target"]
    assert (target.default, target.unset, target.min, target.max) == (-1.0, -1.0, 0.0, axis.sim["stroke_m"])
    assert hmi.skills["GetAxisPosition"].results["Position"].unit == target.unit
