"""One call from a recorded motion to change-point probabilities: eq. 10, then Bayesian detection.

With `bins=(lower, bin_width)` the virtual friction is first averaged over each traversal of a
joint-space bin, so that eq. 7's mean over the samples in a bin sees one value per traversal: at
1 kHz a slow motion leaves dozens of samples in a bin, and a single sharp change point among them
would otherwise be averaged down to a few percent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.bayesian import BayesianDetector, NormalGammaPrior
from jointdep_core.changepoint.errors import ProfileError
from jointdep_core.changepoint.friction import virtual_friction


FLOOR_STRENGTH = 30.0


@dataclass(frozen=True)
class MotionChanges:
    """Change points of one motion, per kept interval (see `VirtualFriction`), for `SegmentationBuilder.add_motion`."""

    t: NDArray[np.float64]
    position: NDArray[np.float64]
    friction: NDArray[np.float64]
    change_probability: NDArray[np.float64]
    change_points: NDArray[np.intp]
    """Indices (into the arrays above) where a segment of the MAP segmentation starts."""
    dropped_nonfinite: int
    dropped_still: int


def _per_bin_traversal(t: NDArray[np.float64], position: NDArray[np.float64], friction: NDArray[np.float64],
                       lower: float, bin_width: float) -> tuple[NDArray[np.float64], ...]:
    """Mean friction of every run of consecutive samples in one bin, placed where eq. 7 needs its border.

    The change 'a new segment starts at run k' is a border between the bins of runs k-1 and k; it is
    placed at the centre of the lower of the two bins (a border in bin q separates bins <= q from > q).
    Runs with less than half the median number of samples (a bin only grazed where the motion starts
    or ends) are left out: their mean is much noisier than the others' and would look like a change.
    """
    index = np.floor((position - lower) / bin_width).astype(np.int64)
    starts = np.flatnonzero(np.r_[True, index[1:] != index[:-1]])
    counts = np.diff(np.r_[starts, index.shape[0]])
    means = np.add.reduceat(friction, starts) / counts
    full = counts >= 0.5 * np.median(counts)
    starts, means, run_bin = starts[full], means[full], index[starts[full]]
    border_bin = np.minimum(run_bin, np.r_[run_bin[:1], run_bin[:-1]])
    return (t[starts], lower + (border_bin + 0.5) * bin_width, means)


def detect_motion(t: NDArray[np.float64], position: NDArray[np.float64], velocity: NDArray[np.float64],
                  force: NDArray[np.float64], *, mass: float = 0.0, min_speed: float = 1e-3,
                  expected_length: float = 100.0, prior: NormalGammaPrior | None = None,
                  truncation: float = 1e-3, bins: tuple[float, float] | None = None,
                  noise_floor: float = 0.0) -> MotionChanges:
    """Virtual friction of the motion (eq. 10) and its change-point posterior (settings as in BayesianDetector).

    `bins=(lower, bin_width)`: detect on one mean value per bin traversal (see the module docstring);
    `expected_length` then counts bins, not samples. Without an explicit `prior`, the empirical one
    is used with `noise_floor` as its relative noise floor (see `NormalGammaPrior.empirical`), held
    with the weight of FLOOR_STRENGTH pseudo-observations so that segments cannot shrink below it.
    """
    friction = virtual_friction(t, position, velocity, force, mass=mass, min_speed=min_speed)
    times, where, values = friction.t, friction.position, friction.friction
    if bins is not None:
        lower, bin_width = bins
        if not (math.isfinite(lower) and math.isfinite(bin_width) and bin_width > 0.0):
            raise ProfileError(f'bins must be a finite lower edge and a positive bin width, got {bins}')
        if values.shape[0]:
            times, where, values = _per_bin_traversal(times, where, values, lower, bin_width)
    if values.shape[0] < 2:
        raise ProfileError(
            f'motion has {friction.friction.shape[0]} moving intervals, need >= 2 '
            f'({friction.dropped_nonfinite} non-finite samples, {friction.dropped_still} still intervals left out)')
    if prior is None and noise_floor > 0.0:
        prior = NormalGammaPrior.empirical(values, alpha=FLOOR_STRENGTH, relative_noise_floor=noise_floor)
    detector = BayesianDetector(expected_length=expected_length, prior=prior, truncation=truncation)
    detector.fit(values)
    return MotionChanges(t=times, position=where, friction=values,
                         change_probability=detector.change_probability, change_points=detector.predict(),
                         dropped_nonfinite=friction.dropped_nonfinite, dropped_still=friction.dropped_still)
