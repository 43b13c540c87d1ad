"""Ramp: a one-dimensional set-point generator with velocity and acceleration limits.

Each ``advance(dt)`` moves the commanded position toward ``goal`` without ever commanding more
than ``max_velocity`` or changing the velocity by more than ``max_acceleration * dt``, and
decelerates in time to stop at the goal (a trapezoidal profile, recomputed every step, so a new
goal or limit takes effect at once). ``stop()`` decelerates to rest as quickly as allowed.
"""

from __future__ import annotations

import math

__all__ = ["Ramp"]


class Ramp:
    """Commanded ``position``/``velocity`` moving toward ``goal`` (None: hold still)."""

    def __init__(self, position: float = 0.0, max_velocity: float = 1.0, max_acceleration: float = 1.0) -> None:
        if not max_velocity > 0 or not max_acceleration > 0:
            raise ValueError("velocity and acceleration limits must be positive")
        self.position = float(position)
        self.velocity = 0.0
        self.goal: float | None = None
        self.max_velocity = float(max_velocity)
        self.max_acceleration = float(max_acceleration)

    @property
    def done(self) -> bool:
        """At rest on the goal (or holding with no goal)."""
        return self.velocity == 0.0 and (self.goal is None or self.position == self.goal)

    def reset(self, position: float) -> None:
        """Hold still at ``position`` (e.g. the measured one after a fault)."""
        self.position = float(position)
        self.velocity = 0.0
        self.goal = None

    def move_to(self, goal: float, max_velocity: float | None = None) -> None:
        self.goal = float(goal)
        if max_velocity is not None:
            if not max_velocity > 0:
                raise ValueError("velocity limit must be positive")
            self.max_velocity = float(max_velocity)

    def stop(self) -> None:
        """Decelerate to rest at the nearest reachable point."""
        v, a = self.velocity, self.max_acceleration
        self.goal = self.position + math.copysign(v * v / (2 * a), v) if v else self.position

    def advance(self, dt: float) -> None:
        if self.goal is None:
            self.velocity = 0.0
            return
        a, vmax = self.max_acceleration, self.max_velocity
        d = self.goal - self.position
        v = self.velocity
        if abs(d) <= 1e-12 and abs(v) <= a * dt:
            self.position, self.velocity = self.goal, 0.0
            return
        # the fastest speed from which we can still stop on the goal (discrete-time safe)
        v_stop = math.sqrt(2 * a * abs(d) + (a * dt / 2) ** 2) - a * dt / 2
        v_target = math.copysign(min(vmax, v_stop), d)
        dv = max(-a * dt, min(a * dt, v_target - v))
        v = max(-vmax, min(vmax, v + dv))
        step = v * dt
        if (d > 0 and step >= d) or (d < 0 and step <= d):
            # the last step lands on the goal (v is at most about a*dt here, by v_stop)
            self.position, self.velocity = self.goal, 0.0
            return
        self.position += step
        self.velocity = v
