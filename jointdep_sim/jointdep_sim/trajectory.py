"""Trapezoidal reference motions: the path a controller follows from one joint position to another."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ['Ramp']


@dataclass(frozen=True)
class Ramp:
    """Accelerate at `acceleration`, cruise at `velocity`, decelerate: from `start` to `goal` (triangular if short)."""

    start: float
    goal: float
    velocity: float
    acceleration: float
    cruise: float = field(init=False)      # top speed reached (below `velocity` on a short move)
    duration: float = field(init=False)    # time from start to goal [s]

    def __post_init__(self) -> None:
        """Work out the top speed and the duration once (`at` runs every physics step)."""
        distance = abs(self.goal - self.start)
        top = min(self.velocity, math.sqrt(distance * self.acceleration))
        object.__setattr__(self, 'cruise', top)
        object.__setattr__(self, 'duration', distance / top + top / self.acceleration if top > 0.0 else 0.0)

    def at(self, t: float) -> tuple[float, float, float]:
        """Reference position, velocity and acceleration at time `t` after the start."""
        top = self.cruise
        total = self.duration
        sign = 1.0 if self.goal >= self.start else -1.0
        if t < 0.0 or top == 0.0:
            return self.start, 0.0, 0.0
        if t >= total:
            return self.goal, 0.0, 0.0
        ramp = top / self.acceleration
        push = sign * self.acceleration
        if t < ramp:
            return self.start + 0.5 * push * t * t, push * t, push
        if t > total - ramp:
            left = total - t
            return self.goal - 0.5 * push * left * left, push * left, -push
        return self.start + sign * (0.5 * top * ramp + top * (t - ramp)), sign * top, 0.0
