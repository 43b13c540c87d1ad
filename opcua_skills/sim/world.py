"""SimWorld: one pybullet DIRECT client (one per device), never the global client; ``gui=True``
opens pybullet's window instead for the first world of a process that has a display.

Every pybullet call made through a world passes ``physicsClientId``. ``pb`` is the pybullet
module, imported with its banner suppressed (pybullet prints from C on connect and when loading
files; ``quiet_stdout`` redirects file descriptors 1 and 2 meanwhile).
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from types import ModuleType
from typing import Any

from .clock import PHYSICS, SimClock

log = logging.getLogger(__name__)

__all__ = ["SimWorld", "pb", "pybullet_data_path", "quiet_stdout"]


def _libc_fflush() -> None:
    with contextlib.suppress(Exception):
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def quiet_stdout() -> Iterator[None]:
    """Send whatever is written to file descriptors 1 and 2 (by C or Python) to /dev/null meanwhile.

    pybullet writes its banner to stderr and URDF warnings to stdout, from C.
    """
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
    except (OSError, ValueError, AttributeError):
        yield  # no usable file descriptors (embedded interpreter): nothing to hide
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        _libc_fflush()
        with contextlib.suppress(Exception):
            sys.stdout.flush()
            sys.stderr.flush()
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def _import_pybullet() -> ModuleType:
    with quiet_stdout():
        import pybullet
    return pybullet


pb: Any = _import_pybullet()


def pybullet_data_path() -> str:
    """The folder of pybullet_data (``kuka_iiwa/model.urdf`` and friends)."""
    import pybullet_data

    return str(pybullet_data.getDataPath())


class SimWorld:
    """A pybullet physics client in DIRECT mode with a fixed time step.

    ``close()`` disconnects (idempotent); afterwards every call raises RuntimeError.
    """

    def __init__(self, dt: float = 1.0 / 240.0, gravity: Sequence[float] = (0.0, 0.0, -9.81),
                 gui: bool = False) -> None:
        self._client: int | None = None
        self.gui = False
        if gui:  # pybullet allows one GUI client per process and needs a display
            if not os.environ.get("DISPLAY"):
                log.warning("no display: the simulation runs without its window")
            else:
                try:
                    self._client = pb.connect(pb.GUI)
                    self.gui = self._client is not None and self._client >= 0
                except pb.error:  # "Only one local in-process GUI connection allowed"
                    self._client = None
                if not self.gui:
                    log.warning("pybullet's window is already open in this process: this world runs without one")
        if not self.gui:
            with quiet_stdout():
                self._client = pb.connect(pb.DIRECT)
        if self._client is None or self._client < 0:
            raise RuntimeError("pybullet could not connect a DIRECT client")
        self.dt = float(dt)
        pb.setTimeStep(self.dt, physicsClientId=self._client)
        pb.setGravity(*gravity, physicsClientId=self._client)
        self.step_count = 0

    @property
    def client(self) -> int:
        """The physicsClientId to pass to every pybullet call."""
        if self._client is None:
            raise RuntimeError("the simulation world is closed")
        return self._client

    @property
    def closed(self) -> bool:
        return self._client is None

    def step(self) -> None:
        """One stepSimulation of ``dt``."""
        pb.stepSimulation(physicsClientId=self.client)
        self.step_count += 1

    def attach(self, clock: SimClock) -> Callable[[], None]:
        """Step this world on every step of ``clock`` (order PHYSICS); returns the remover."""
        if abs(clock.dt - self.dt) > 1e-12:
            raise ValueError(f"world dt {self.dt} differs from clock dt {clock.dt}")
        return clock.add_step_callback(self.step, PHYSICS)

    def load_urdf(self, path: str, *args: Any, **kwargs: Any) -> int:
        """``loadURDF`` in this world (a relative path is looked up in pybullet_data)."""
        if not os.path.isabs(path):
            candidate = os.path.join(pybullet_data_path(), path)
            if os.path.exists(candidate):
                path = candidate
        with quiet_stdout():
            body = pb.loadURDF(path, *args, physicsClientId=self.client, **kwargs)
        return int(body)

    def call(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        """``fn(*args, physicsClientId=<this world>, **kwargs)`` for any other pybullet function."""
        return fn(*args, physicsClientId=self.client, **kwargs)

    def close(self) -> None:
        """Disconnect the client; safe to call twice."""
        client, self._client = self._client, None
        if client is not None:
            with contextlib.suppress(Exception):
                pb.disconnect(physicsClientId=client)

    def __enter__(self) -> SimWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:  # a forgotten world must not leak a physics server
        with contextlib.suppress(Exception):
            self.close()
