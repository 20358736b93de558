"""Seeded piecewise-constant signals with known change points, for tests and benchmarks of the detectors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.errors import ChangePointError


@dataclass(frozen=True)
class PiecewiseConstant:
    """A noisy piecewise-constant signal: `change_points[k]` is the first sample of segment k + 1."""

    signal: NDArray[np.float64]
    change_points: NDArray[np.intp]
    levels: NDArray[np.float64]
    noise_std: float


def piecewise_constant(rng: np.random.Generator, *, samples: int, changes: int, noise_std: float = 1.0,
                       min_length: int = 30, min_jump: float = 3.0, max_jump: float = 6.0,
                       offset: float = 0.0) -> PiecewiseConstant:
    """`changes` change points at random places, every segment >= `min_length` samples, Gaussian noise.

    Each jump between consecutive levels has a random sign and a size drawn uniformly in
    [min_jump, max_jump] noise standard deviations; the first level is `offset`.
    """
    if changes < 0 or min_length < 1 or samples < (changes + 1) * min_length:
        raise ChangePointError(
            f'cannot place {changes} change points with segments >= {min_length} in {samples} samples')
    if not (noise_std > 0.0 and 0.0 <= min_jump <= max_jump):
        raise ChangePointError(
            f'need noise_std > 0 and 0 <= min_jump <= max_jump, got {noise_std}, {min_jump}, {max_jump}')
    # Spare samples beyond the minimum lengths, spread over the segments by sorted uniform cuts.
    spare = samples - (changes + 1) * min_length
    cuts = np.sort(rng.integers(0, spare + 1, size=changes))
    change_points = (cuts + min_length * np.arange(1, changes + 1)).astype(np.intp)
    jumps = rng.choice([-1.0, 1.0], size=changes) * rng.uniform(min_jump, max_jump, size=changes) * noise_std
    levels = offset + np.concatenate(([0.0], np.cumsum(jumps)))
    segment = np.searchsorted(change_points, np.arange(samples), side='right')
    signal = levels[segment] + rng.normal(0.0, noise_std, size=samples)
    return PiecewiseConstant(signal=signal, change_points=change_points, levels=levels, noise_std=noise_std)
