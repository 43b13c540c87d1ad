"""Inverse kinematics of a serial arm, accurate to a tenth of a millimetre.

pybullet's ``calculateInverseKinematics`` either ignores the joint limits (plain damped least
squares) or stops millimetres short of the target (its null-space variant), so ``IkSolver``
iterates its own damped least squares with pybullet's forward kinematics and Jacobian:
``dq = J^T (J J^T + lambda^2 I)^-1 e`` with damping shrinking as the error does, a null-space
pull toward a rest pose, joint limits clamped every iteration and several seeds tried in turn.
It works on a private copy of the arm in a kinematics-only DIRECT client that is never stepped,
so solving neither disturbs the simulated arm nor depends on its physics; ``solve_async`` yields
to the loop every few iterations.
"""

from __future__ import annotations

import asyncio
import math
from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from .models import IIWA_URDF, ArmModel, load_arm
from .world import SimWorld, pb

__all__ = ["IkResult", "IkSolver"]


@dataclass(frozen=True)
class IkResult:
    joints: list[float]
    error: float
    """Distance from the reached TCP position to the target (m)."""
    iterations: int

    @property
    def ok(self) -> bool:
        return math.isfinite(self.error)


class IkSolver:
    """Position IK for the end-effector link of ``urdf`` (default: the KUKA iiwa)."""

    def __init__(self, rest_pose: Sequence[float], urdf: str = IIWA_URDF, *, tolerance: float = 1e-5,
                 max_iterations: int = 300, limit_margin: float = 0.01) -> None:
        self.world = SimWorld(gravity=(0.0, 0.0, 0.0))
        self.arm: ArmModel = load_arm(self.world, urdf=urdf)
        n = len(self.arm.joints)
        if len(rest_pose) != n:
            raise ValueError(f"rest pose needs {n} values")
        self.rest = np.array(rest_pose, dtype=float)
        self.lower = np.array(self.arm.lower) + limit_margin
        self.upper = np.array(self.arm.upper) - limit_margin
        self.tolerance = tolerance
        self.max_iterations = max_iterations

    def close(self) -> None:
        self.world.close()

    def forward(self, q: Sequence[float]) -> list[float]:
        """TCP position for joint positions ``q``."""
        self.arm.set_joints(list(q))
        return self.arm.tcp()

    def seeds(self, target: Sequence[float], current: Sequence[float]) -> list[list[float]]:
        """Starting poses: the current one, the rest pose, and the rest pose turned to the target."""
        yaw = math.atan2(target[1], target[0])
        turned = [list(self.rest) for _ in range(3)]
        for pose, (shoulder, elbow) in zip(turned, [(0.5, -1.2), (1.0, -0.5), (0.0, -1.8)], strict=True):
            pose[0], pose[1], pose[3] = yaw, shoulder, elbow
        return [list(current), list(self.rest), *turned]

    def _iterate(self, target: np.ndarray, q0: Iterable[float]) -> Iterator[tuple[np.ndarray, float, int]]:
        q = np.clip(np.array(list(q0), dtype=float), self.lower, self.upper)
        n = len(q)
        zeros = [0.0] * n
        client = self.world.client
        for i in range(self.max_iterations + 1):
            e = target - np.array(self.forward(q))
            err = float(np.linalg.norm(e))
            yield q, err, i
            if err < self.tolerance or i == self.max_iterations:
                return
            lin, _ = pb.calculateJacobian(self.arm.body, self.arm.tcp_link, [0.0, 0.0, 0.0], list(q), zeros,
                                          zeros, physicsClientId=client)
            jac = np.array(lin)
            lam = min(0.1, 0.5 * err)
            damped = jac.T @ np.linalg.inv(jac @ jac.T + lam * lam * np.eye(3))
            null = np.eye(n) - np.linalg.pinv(jac) @ jac
            dq = damped @ e + null @ (0.05 * (self.rest - q))
            norm = float(np.linalg.norm(dq))
            if norm > 0.3:
                dq *= 0.3 / norm
            q = np.clip(q + dq, self.lower, self.upper)

    def solve(self, target: Sequence[float], current: Sequence[float]) -> IkResult:
        """Best solution over the seeds (stops at the first within tolerance)."""
        best, total = IkResult(list(current), math.inf, 0), 0
        goal = np.array(target, dtype=float)
        for seed in self.seeds(target, current):
            q, err, i = deque(self._iterate(goal, seed), maxlen=1)[0]
            total += i
            best = IkResult([float(v) for v in q], err, total) if err < best.error else best
            if err < self.tolerance * 10:
                break
        return IkResult(best.joints, best.error, total)

    async def solve_async(self, target: Sequence[float], current: Sequence[float], yield_every: int = 5) -> IkResult:
        """``solve``, yielding to the loop every ``yield_every`` iterations (about 1 ms)."""
        best, total = IkResult(list(current), math.inf, 0), 0
        goal = np.array(target, dtype=float)
        for seed in self.seeds(target, current):
            last = None
            for last in self._iterate(goal, seed):
                if last[2] % yield_every == yield_every - 1:
                    await asyncio.sleep(0)
            assert last is not None
            q, err, i = last
            total += i
            best = IkResult([float(v) for v in q], err, total) if err < best.error else best
            if err < self.tolerance * 10:
                break
        return IkResult(best.joints, best.error, total)
