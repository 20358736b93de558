"""Segment borders in joint space (paper eq. 7), accumulated over motions so the profile is learned while exploring.

b[q] = (sum of P(change at s) over the samples s whose position lies in bin q) / (their number),
over every motion added so far; bins no motion has crossed keep the prior. Only per-bin sums and
counts are stored, so adding a motion costs O(its samples) and the order of motions is irrelevant.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.segments import Segmentation, SegmentationError, bin_count


class SegmentationBuilder:
    """Per-bin border probabilities of one joint from the change-point probabilities of its motions."""

    def __init__(self, joint: str, lower: float, upper: float, *, bin_width: float, prior: float) -> None:
        if not (math.isfinite(prior) and 0.0 <= prior <= 1.0):
            raise ChangePointError(f'segmentation of {joint}: prior border probability must lie in [0, 1], got {prior}')
        try:  # the bin layout is checked once, by the type that will carry it
            self._empty = Segmentation.constant(joint, lower, upper, bin_width, prior)
        except SegmentationError as exc:
            raise ChangePointError(str(exc)) from exc
        count = bin_count(lower, upper, bin_width)
        self._sums = np.zeros(count)
        self._counts = np.zeros(count, dtype=np.int64)

    def add_motion(self, positions: NDArray[np.float64], cp_probability: NDArray[np.float64]) -> None:
        """Add one motion: position and P(change point) of each of its samples (outside the range: edge bins)."""
        where = np.asarray(positions, dtype=np.float64)
        probability = np.asarray(cp_probability, dtype=np.float64)
        joint = self._empty.joint
        if where.ndim != 1 or where.shape != probability.shape:
            raise ChangePointError(
                f'segmentation of {joint}: positions and probabilities must be 1-D of one length, '
                f'got shapes {where.shape} and {probability.shape}')
        if not np.all(np.isfinite(where)):
            raise ChangePointError(f'segmentation of {joint}: positions must be finite')
        if not (np.all(np.isfinite(probability)) and np.all(probability >= 0.0) and np.all(probability <= 1.0)):
            raise ChangePointError(f'segmentation of {joint}: change-point probabilities must lie in [0, 1]')
        bins = self._empty.bin_of(where)
        self._sums += np.bincount(bins, weights=probability, minlength=self._sums.shape[0])
        self._counts += np.bincount(bins, minlength=self._counts.shape[0])

    @property
    def samples(self) -> int:
        """Number of samples added over all motions."""
        return int(self._counts.sum())

    def segmentation(self) -> Segmentation:
        """The border probabilities so far: per-bin mean over all samples, the prior where there are none."""
        empty = self._empty
        seen = self._counts > 0
        border = empty.border_probability.copy()
        border[seen] = np.clip(self._sums[seen] / self._counts[seen], 0.0, 1.0)
        return Segmentation(empty.joint, empty.lower, empty.upper, empty.bin_width, border, self.samples)
