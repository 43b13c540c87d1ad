"""CellRenderer (web/render.py): the cell's models, built by the drivers' own code, posed from published values."""

from __future__ import annotations

import struct
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from opcua_skills.model import load_cell
from opcua_skills.sim.world import pb
from opcua_skills.web.render import CellRenderer, Placement, placements, png_bytes

HOME = [0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0]


@pytest.fixture(scope="module")
def paper(devices_dir: Path) -> Iterator[CellRenderer]:
    renderer = CellRenderer(placements(*load_cell(devices_dir / "cell.yaml")), 160, 120)
    yield renderer
    renderer.close()


def size_of(png: bytes) -> tuple[int, int]:
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    return width, height


def test_png_bytes_is_a_png_that_decodes_to_the_same_pixels() -> None:
    rgb = np.arange(4 * 3 * 3, dtype=np.uint8).reshape(3, 4, 3)
    png = png_bytes(rgb)
    assert size_of(png) == (4, 3)
    idat = png.index(b"IDAT")
    length = struct.unpack(">I", png[idat - 4:idat])[0]
    rows = np.frombuffer(zlib.decompress(png[idat + 4:idat + 4 + length]), dtype=np.uint8).reshape(3, 13)
    assert (rows[:, 0] == 0).all() and (rows[:, 1:].reshape(3, 4, 3) == rgb).all()


def test_only_devices_with_a_model_and_a_picture_block_are_drawn(paper: CellRenderer) -> None:
    assert paper.covered == ["Axis", "Robot"]  # the safety base and the HMI have no model: the schematic's


def test_a_frame_follows_the_published_joints_and_the_same_values_draw_the_same_frame(paper: CellRenderer) -> None:
    home = paper.render({"Robot": {"JointPositions": HOME}, "Axis": {"Position": 0.0}})
    turned = paper.render({"Robot": {"JointPositions": [1.0, *HOME[1:]]}, "Axis": {"Position": 0.0}})
    slid = paper.render({"Robot": {"JointPositions": [1.0, *HOME[1:]]}, "Axis": {"Position": 0.8}})
    again = paper.render({"Robot": {"JointPositions": HOME}, "Axis": {"Position": 0.0}})
    assert size_of(home.png) == (160, 120)
    assert len({home.png, turned.png, slid.png}) == 3 and again.png == home.png
    assert home.cpu_ms > 0 and home.wall_ms > 0
    world = paper.world
    robot_body = paper._joints[[b.device for b in paper._joints].index("Robot")].body
    assert world.call(pb.getJointState, robot_body, 0)[0] == pytest.approx(0.0)


def test_missing_or_unusable_values_leave_the_model_where_it_was(paper: CellRenderer) -> None:
    base = paper.render({"Robot": {"JointPositions": HOME}, "Axis": {"Position": 0.3}})
    for junk in ({}, {"Robot": {"JointPositions": None}}, {"Axis": {"Position": "far"}},
                 {"Robot": {"JointPositions": [float("nan")] * 7}, "Axis": {"Position": True}}):
        assert paper.render(junk).png == base.png


def test_bodies_follow_their_position_in_the_cell_and_undriven_ones_are_left_out(devices_dir: Path) -> None:
    cell, specs = load_cell(devices_dir / "transfer" / "cell.yaml")
    gripper = next(s for s in specs if s.device == "Gripper")
    renderer = CellRenderer([Placement(gripper, (1.0, 2.0, 0.5), 90.0)], 64, 48)
    try:
        w = renderer.world
        (box,) = [b.body for b in renderer._poses]
        # two station tops, the box and the floor plate: the cup, which nothing published places, is gone
        assert w.call(pb.getNumBodies) == 4
        renderer.render({"Gripper": {"BoxX": 0.5, "BoxY": -0.3, "BoxZ": 0.275}})
        pos, _ = w.call(pb.getBasePositionAndOrientation, box)
        assert pos == pytest.approx((1.0 + 0.3, 2.0 + 0.5, 0.5 + 0.275), abs=1e-6)  # turned 90 degrees, moved
    finally:
        renderer.close()
