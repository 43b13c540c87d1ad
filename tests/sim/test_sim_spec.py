"""A device file's ``sim:`` block is typed by its driver: a wrong key or value fails at load, with the line."""

from __future__ import annotations

from pathlib import Path

import pytest

from opcua_skills.drivers.base import DeviceState
from opcua_skills.drivers.linear_axis import AxisSim, LinearAxis
from opcua_skills.model import SpecError, load_device

DEVICES = Path(__file__).resolve().parents[2] / "devices"


def _line(text: str, needle: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


@pytest.mark.parametrize(("old", "new", "reason"), [
    ("stroke_m: 1.0", "strok_m: 1.0", "unknown key 'strok_m' in sim"),
    ("speed: 1.0 ", "speed: fastest ", "sim.speed: sim speed must be a number"),
    ("max_force_n: 200.0", "max_force_n: -5", "sim.max_force_n: Input should be greater than 0"),
])
def test_sim_key_misspelled_or_mistyped_fails_at_load_with_its_line(old: str, new: str, reason: str) -> None:
    text = (DEVICES / "axis.yaml").read_text().replace(old, new)
    with pytest.raises(SpecError) as err:
        load_device("axis.yaml", text=text)
    assert err.value.reason.startswith(reason)
    assert err.value.line == _line(text, new.split(":")[0])


def test_sim_block_for_a_driver_without_one_is_refused() -> None:
    text = (DEVICES / "station.yaml").read_text() + "sim: {speed: 2}\n"
    with pytest.raises(SpecError, match="driver testdouble takes no sim: options"):
        load_device("station.yaml", text=text)


def test_driver_reads_the_typed_sim_block_with_its_defaults() -> None:
    spec = load_device(DEVICES / "axis.yaml")
    driver = LinearAxis(spec, DeviceState(spec), None, sim={"speed": "max"})
    assert isinstance(driver.sim, AxisSim)
    assert driver.stroke == spec.sim["stroke_m"] and driver.brake_force == driver.max_force
    assert driver.sim.speed == "max"
