"""Virtual friction (paper eq. 10): the joint's resistance per sample, piecewise constant where the mechanism's is.

Eq. 10 says a moving joint loses speed to friction as v_next = sqrt(v^2 - c_f v dt). With the
applied force F doing work as well, the energy balance over one sampling interval is

    M (v_next^2 - v^2) / 2 = F_mean dx - f |dx|

(M the effective mass or inertia of the moving part, dx the displacement, f the resistance).
Solved for f, this is the virtual friction we return, in newtons for a prismatic joint and
newton-metres for a revolute one; the paper's constant is c_f = 2 f / M. With `mass=0` (the
default, for slow velocity-controlled motions) it reduces to the applied force along the motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.errors import ProfileError


@dataclass(frozen=True)
class VirtualFriction:
    """Resistance of every kept sampling interval, at the interval's midpoint time and position."""

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    friction: NDArray[np.float64]
    dropped_nonfinite: int
    """Samples dropped because t, position, velocity or force was NaN or infinite."""
    dropped_still: int
    """Intervals dropped because the joint moved slower than `min_speed` (no friction is observable)."""


def applied_force(wrench: NDArray[np.float64], *, mode: Literal['project', 'sum'] = 'project',
                  axis: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Force along the joint's motion from an (n, k) array of measured components.

    `project`: the components projected on the unit vector of `axis` (the motion direction in the
    sensor frame). `sum`: the plain sum of the components, as in the paper's PR2 experiment,
    where the motion is not known in the sensor frame.
    """
    values = np.asarray(wrench, dtype=np.float64)
    if values.ndim != 2:
        raise ProfileError(f'wrench must be an (n, k) array, got shape {values.shape}')
    if mode == 'sum':
        return values.sum(axis=1)
    if mode != 'project':
        raise ProfileError(f"force mode must be 'project' or 'sum', got {mode!r}")
    if axis is None:
        raise ProfileError("force mode 'project' needs the motion axis")
    direction = np.asarray(axis, dtype=np.float64)
    norm = float(np.linalg.norm(direction)) if direction.shape == (values.shape[1],) else math.nan
    if not (math.isfinite(norm) and norm > 0.0):
        raise ProfileError(f'axis must be a finite non-zero vector of {values.shape[1]} components, got {axis}')
    return values @ (direction / norm)


def virtual_friction(t: NDArray[np.float64], position: NDArray[np.float64], velocity: NDArray[np.float64],
                     force: NDArray[np.float64], *, mass: float = 0.0, min_speed: float = 1e-3) -> VirtualFriction:
    """Eq. 10 solved for the resistance f over every interval between consecutive finite samples.

    `force` is the applied force along the joint (see `applied_force`); `min_speed` (m/s or rad/s)
    is the mean speed below which an interval counts as still and is dropped. Time must increase.
    """
    if not (math.isfinite(mass) and mass >= 0.0):
        raise ProfileError(f'mass must be finite and >= 0, got {mass}')
    if not (math.isfinite(min_speed) and min_speed > 0.0):
        raise ProfileError(f'min_speed must be finite and > 0, got {min_speed}')
    columns = [np.asarray(c, dtype=np.float64) for c in (t, position, velocity, force)]
    if any(c.ndim != 1 for c in columns) or len({c.shape[0] for c in columns}) != 1:
        raise ProfileError(
            f't, position, velocity, force must be 1-D of one length, got shapes {[c.shape for c in columns]}')
    finite = np.logical_and.reduce([np.isfinite(c) for c in columns])
    time, x, v, f = (c[finite] for c in columns)
    dt, dx = np.diff(time), np.diff(x)
    backwards = np.flatnonzero(dt <= 0.0)
    if backwards.size:
        k = int(np.flatnonzero(finite)[backwards[0] + 1])
        raise ProfileError(f'time must increase: sample {k} has t={columns[0][k]} after t={time[backwards[0]]}')
    moving = np.abs(dx) >= min_speed * dt
    work = 0.5 * (f[1:] + f[:-1]) * dx - 0.5 * mass * (v[1:] ** 2 - v[:-1] ** 2)
    resistance = work[moving] / np.abs(dx[moving])
    return VirtualFriction(t=0.5 * (time[1:] + time[:-1])[moving], position=0.5 * (x[1:] + x[:-1])[moving],
                           friction=resistance, dropped_nonfinite=int(np.count_nonzero(~finite)),
                           dropped_still=int(np.count_nonzero(~moving)))
