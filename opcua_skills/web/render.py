"""CellRenderer: a picture of a cell, rendered off-screen by pybullet from published values.

One DIRECT world (no gravity, never stepped) holds the model of every placed device whose
driver has one, built by the driver's ``build_model`` exactly as the driver's own ``start``
builds it (the same URDFs and shapes), then moved to the device's place in the cell (a cell
file's ``place``/``yaw_deg``). ``render(values)`` sets each model's joints and body positions
from the values its device file's ``picture:`` block names - the state its server publishes -
and returns a PNG from pybullet's TinyRenderer (CPU only, no display, no GPU). A movable body
that no published variable drives is left out rather than drawn where it was built.

pybullet holds the GIL while it renders, so the dashboard runs a renderer in a worker process:
``worker_init`` / ``worker_render`` are that process's entry points (``picture.py``).
"""

from __future__ import annotations

import math
import struct
import time
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..drivers.base import load_driver
from ..drivers.simulated import SimulatedDriver
from ..model import CellSpec, DeviceSpec
from ..sim.world import SimWorld, pb

__all__ = ["CellRenderer", "Frame", "Placement", "placements", "png_bytes", "worker_init", "worker_render"]

FLOOR_RGBA = [0.86, 0.87, 0.89, 1.0]


@dataclass(frozen=True)
class Placement:
    """One device of the picture: its device file and where its simulation's origin stands."""

    spec: DeviceSpec
    place: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0


def placements(cell: CellSpec, specs: Sequence[DeviceSpec]) -> list[Placement]:
    """The cell's devices with their places (``load_cell``'s two results)."""
    return [Placement(spec, entry.place, entry.yaw_deg) for entry, spec in zip(cell.devices, specs, strict=True)]


@dataclass(frozen=True)
class Frame:
    png: bytes
    wall_ms: float
    cpu_ms: float
    """The renderer's CPU time for this frame (its process's, so the render alone in a worker)."""


@dataclass
class _Binding:
    device: str
    body: int
    joints: list[int] = field(default_factory=list)
    names: list[str] = field(default_factory=list)
    orientation: Sequence[float] = (0.0, 0.0, 0.0, 1.0)


def png_bytes(rgb: np.ndarray) -> bytes:
    """An 8-bit RGB image (height x width x 3) as PNG (zlib level 1: fast, a few tens of kB)."""
    height, width, _ = rgb.shape
    rows = np.empty((height, width * 3 + 1), dtype=np.uint8)
    rows[:, 0] = 0  # filter type none
    rows[:, 1:] = rgb.reshape(height, width * 3)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(rows.tobytes(), 1)) + chunk(b"IEND", b""))


class CellRenderer:
    """The placed devices' models in one world (module docstring); ``covered``: the devices drawn."""

    def __init__(self, devices: Sequence[Placement], width: int = 480, height: int = 320) -> None:
        self.width, self.height = width, height
        self.world = SimWorld(gravity=(0.0, 0.0, 0.0))
        self.covered: list[str] = []
        self.skipped: dict[str, str] = {}
        self._joints: list[_Binding] = []
        self._poses: list[_Binding] = []
        self._places: dict[str, tuple[Sequence[float], Sequence[float]]] = {}
        w = self.world
        for placed in devices:
            spec, picture = placed.spec, placed.spec.picture
            if not picture.joints and not picture.poses:
                continue
            try:
                driver = load_driver(spec.driver)
            except ValueError as exc:
                self.skipped[spec.device] = str(exc)
                continue
            if not issubclass(driver, SimulatedDriver):
                self.skipped[spec.device] = f"driver {spec.driver} has no model"
                continue
            first = w.call(pb.getNumBodies)
            model = driver.build_model(w, driver.sim_spec.model_validate(spec.sim))
            if model is None:
                self.skipped[spec.device] = f"driver {spec.driver} has no model"
                continue
            turn = pb.getQuaternionFromEuler([0.0, 0.0, math.radians(placed.yaw_deg)])
            for body in [w.call(pb.getBodyUniqueId, i) for i in range(first, w.call(pb.getNumBodies))]:
                pos, orn = w.call(pb.getBasePositionAndOrientation, body)
                w.call(pb.resetBasePositionAndOrientation, body, *pb.multiplyTransforms(placed.place, turn, pos, orn))
            for part, var in picture.joints.items():
                body, joints = model.joints[part]
                self._joints.append(_Binding(spec.device, body, list(joints), [var]))
            for part, body in model.bodies.items():
                names = picture.poses.get(part)
                if names is None:
                    w.call(pb.removeBody, body)  # nothing published says where it is
                    continue
                _pos, orn = w.call(pb.getBasePositionAndOrientation, body)
                self._poses.append(_Binding(spec.device, body, [], [names] if isinstance(names, str) else list(names),
                                            orn))
            self._places[spec.device] = (tuple(placed.place), turn)
            self.covered.append(spec.device)
        self.view, self.projection = self._camera()

    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        w = self.world
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for i in range(w.call(pb.getNumBodies)):
            body = w.call(pb.getBodyUniqueId, i)
            for link in range(-1, w.call(pb.getNumJoints, body)):
                a, b = w.call(pb.getAABB, body, link)
                lo, hi = np.minimum(lo, a), np.maximum(hi, b)
        if not np.all(np.isfinite(lo)):
            return np.zeros(3), np.ones(3)
        return lo, hi

    def _camera(self) -> tuple[Any, Any]:
        """Look at the whole cell from the front right, a little from above, on a floor plate."""
        lo, hi = self._bounds()
        centre, radius = (lo + hi) / 2, max(float(np.linalg.norm(hi - lo)) / 2, 0.3)
        w = self.world
        floor = [max(hi[0] - lo[0], 0.5) / 2 + 0.15, max(hi[1] - lo[1], 0.5) / 2 + 0.15, 0.005]
        look = w.call(pb.createVisualShape, pb.GEOM_BOX, halfExtents=floor, rgbaColor=FLOOR_RGBA)
        w.call(pb.createMultiBody, baseMass=0.0, baseVisualShapeIndex=look,
               basePosition=[float(centre[0]), float(centre[1]), min(float(lo[2]), 0.0) - 0.04])
        fov = 40.0
        distance = radius / math.sin(math.radians(fov / 2)) * 1.05  # room for a pose taller than the first
        target = [float(centre[0]), float(centre[1]), float(centre[2]) + 0.1 * radius]
        view = pb.computeViewMatrixFromYawPitchRoll(target, distance, 35.0, -28.0, 0.0, 2)
        projection = pb.computeProjectionMatrixFOV(fov, self.width / self.height, 0.05, distance * 4)
        return view, projection

    def pose(self, values: Mapping[str, Mapping[str, Any]]) -> None:
        """Set every bound joint and body from ``values[device][variable]`` (missing or
        non-numeric values leave the part where it is)."""
        w = self.world
        for b in self._joints:
            value = values.get(b.device, {}).get(b.names[0])
            seq: Any = value if isinstance(value, list | tuple) else [value]
            for joint, q in zip(b.joints, seq, strict=False):
                if _number(q):
                    w.call(pb.resetJointState, b.body, joint, float(q))
        for b in self._poses:
            got = values.get(b.device, {})
            xyz: Any = got.get(b.names[0]) if len(b.names) == 1 else [got.get(n) for n in b.names]
            if not isinstance(xyz, list | tuple) or len(xyz) != 3 or not all(_number(v) for v in xyz):
                continue
            place, turn = self._places[b.device]
            pos, orn = pb.multiplyTransforms(place, turn, [float(v) for v in xyz], b.orientation)
            w.call(pb.resetBasePositionAndOrientation, b.body, pos, orn)

    def render(self, values: Mapping[str, Mapping[str, Any]]) -> Frame:
        """Pose the models from ``values`` and draw them."""
        t0, c0 = time.perf_counter(), time.process_time()
        self.pose(values)
        _w, _h, rgba, _depth, _seg = self.world.call(
            pb.getCameraImage, self.width, self.height, self.view, self.projection, renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK, lightDirection=[1.0, -0.6, 2.0])
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4)[:, :, :3]
        png = png_bytes(rgb)
        return Frame(png, (time.perf_counter() - t0) * 1000, (time.process_time() - c0) * 1000)

    def close(self) -> None:
        self.world.close()


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


# -- the worker process's entry points -------------------------------------------------------

_renderer: CellRenderer | None = None


def worker_init(devices: Sequence[Placement], width: int, height: int) -> None:
    """Build this process's renderer (a ProcessPoolExecutor's initializer)."""
    global _renderer
    _renderer = CellRenderer(devices, width, height)


def worker_covered() -> tuple[list[str], dict[str, str]]:
    """The devices this process's renderer draws, and why the others are left out."""
    assert _renderer is not None, "worker_init first"
    return list(_renderer.covered), dict(_renderer.skipped)


def worker_render(values: Mapping[str, Mapping[str, Any]]) -> Frame:
    """One frame of this process's renderer."""
    assert _renderer is not None, "worker_init first"
    return _renderer.render(values)
