"""The ``picture:`` block of a device file and a cell's ``place``: bad ones fail at load with the
line and the reason; the shipped files declare what drives their models."""

from __future__ import annotations

from pathlib import Path

import pytest

from opcua_skills.model import SpecError, load_cell, load_device

ARM = """\
device: Arm
driver: robot_arm
state:
  JointPositions: {type: Double, unit: rad, length: 7}
  Moving:         {type: Boolean}
  TcpPosition:    {type: Double, unit: m, length: 3}
  TcpX:           {type: Double, unit: m}
picture:
{picture}
"""


def load(picture: str) -> None:
    load_device("arm.yaml", text=ARM.replace("{picture}", picture))


def test_a_picture_naming_the_models_joints_with_a_numeric_variable_loads() -> None:
    spec = load_device("arm.yaml", text=ARM.replace("{picture}", "  joints: {arm: JointPositions}"))
    assert spec.picture.joints == {"arm": "JointPositions"} and spec.picture.variables() == ["JointPositions"]


@pytest.mark.parametrize(("picture", "reason"), [
    ("  joints: {arm: Nowhere}", "picture: joints.arm names undefined state variable 'Nowhere'"),
    ("  joints: {arm: Moving}", "picture: joints.arm: Moving is Boolean, not a number"),
    ("  joints: {elbow: JointPositions}", "driver robot_arm's model has no joint group 'elbow' (it has: arm)"),
    ("  poses: {box: [TcpX, TcpX, TcpX]}", "driver robot_arm's model has no body 'box' (it has: none)"),
    ("  poses: {box: [TcpX, TcpX]}", "give three variables [x, y, z] or one of length 3, not 2"),
    ("  poses: {box: TcpX}", "picture: poses.box: TcpX must have length 3 (x, y, z)"),
    ("  poses: {box: [TcpPosition, TcpX, TcpX]}", "picture: poses.box: TcpPosition is an array, not one coordinate"),
    ("  colour: red", "unknown key 'colour' in picture"),
])
def test_a_bad_picture_block_fails_at_load_with_its_line_and_reason(picture: str, reason: str) -> None:
    with pytest.raises(SpecError) as info:
        load(picture)
    assert reason in str(info.value)
    assert info.value.line >= 8  # the picture: block's lines, not the file's start


def test_a_driver_without_a_model_takes_no_picture(devices_dir: Path) -> None:
    text = (devices_dir / "station.yaml").read_text() + "picture:\n  joints: {slide: Position}\n"
    with pytest.raises(SpecError, match="driver testdouble's model has no joint group 'slide'"):
        load_device("station.yaml", text=text)


def test_a_cell_place_must_be_three_finite_numbers(tmp_path: Path, devices_dir: Path) -> None:
    (tmp_path / "axis.yaml").write_text((devices_dir / "axis.yaml").read_text())
    cell = tmp_path / "cell.yaml"
    cell.write_text("cell: C\ndevices:\n  - {file: axis.yaml, place: [0.0, .nan, 0.0]}\n")
    with pytest.raises(SpecError, match="must be finite numbers"):
        load_cell(cell)
    cell.write_text("cell: C\ndevices:\n  - {file: axis.yaml, place: [0.0, 1.0]}\n")
    with pytest.raises(SpecError, match="place"):
        load_cell(cell)


def test_the_shipped_cells_say_what_drives_every_simulated_model(devices_dir: Path) -> None:
    for file in ("cell.yaml", "transfer/cell.yaml"):
        cell, specs = load_cell(devices_dir / file)
        simulated = [s for s in specs if s.driver in ("robot_arm", "linear_axis", "vacuum_gripper")]
        assert simulated and all(s.picture.joints or s.picture.poses for s in simulated), file
