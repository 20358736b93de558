"""Candidate query configurations: one joint moved from the current configuration (paper Sec. IV-A.2)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from jointdep_core.belief import Belief, BeliefError
from jointdep_core.segments import AMBIGUOUS_BORDER, is_motion

__all__ = ['candidate_configurations']

# How a moved joint's target is drawn: exactly at a limit, within 10 % of the range from a limit,
# around a bin drawn in proportion to its border probability, or uniformly over the range.
KIND_SHARES = (0.1, 0.2, 0.3, 0.4)
NEAR_LIMIT_SHARE = 0.1
BORDER_SPREAD_BINS = (1.0, 3.5)


def candidate_configurations(belief: Belief, current: NDArray[np.float64], *, count: int,
                             rng: np.random.Generator) -> NDArray[np.float64]:
    """`count` configurations of shape (count, N): row 0 is `current` itself, every other row moves one joint.

    Targets inside a bin that probably holds a border, and targets too near to be a motion (`is_motion`), are
    replaced by the current position.
    """
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise BeliefError(f'candidates: need a positive integer count, got {count!r}')
    start = np.asarray(current, dtype=np.float64)
    joints = belief.joints
    if start.shape != (len(joints),):
        raise BeliefError(f'current configuration: expected shape ({len(joints)},), got {start.shape}')
    lower = np.array([joint.lower for joint in joints])
    upper = np.array([joint.upper for joint in joints])
    span = upper - lower
    moves = count - 1
    moved = rng.integers(len(joints), size=moves)
    kind = rng.choice(len(KIND_SHARES), size=moves, p=KIND_SHARES)
    at_upper = rng.random(moves) < 0.5
    offset = rng.random(moves)
    targets = lower[moved] + offset * span[moved]                                   # uniform
    limit = np.where(at_upper, upper[moved], lower[moved])
    targets = np.where(kind == 0, limit, targets)
    inset = offset * NEAR_LIMIT_SHARE * span[moved]
    targets = np.where(kind == 1, np.where(at_upper, upper[moved] - inset, lower[moved] + inset), targets)
    for column, joint in enumerate(joints):
        rows = np.flatnonzero((kind == 2) & (moved == column))
        if rows.size:
            targets[rows] = _near_borders(belief, joint.name, rows.size, rng)
    targets = np.clip(targets, lower[moved], upper[moved])
    for column, joint in enumerate(joints):
        rows = np.flatnonzero(moved == column)
        segmentation = belief.segmentation(joint.name)
        ambiguous = segmentation.border_probability[segmentation.bin_of(targets[rows])] > AMBIGUOUS_BORDER
        still = ~is_motion(segmentation.bin_width, start[column], targets[rows])
        targets[rows[ambiguous | still]] = start[column]
    configs = np.tile(start, (count, 1))
    configs[np.arange(1, count), moved] = targets
    return configs


def _near_borders(belief: Belief, joint: str, size: int, rng: np.random.Generator) -> NDArray[np.float64]:
    """Positions around bins drawn in proportion to their border probability (uniform if there is none).

    The two bins on either side of the border's edge are skipped: the border lies somewhere inside
    them, so a query there is on an unknown side of it at the model's resolution.
    """
    segmentation = belief.segmentation(joint)
    border = segmentation.border_probability
    total = border.sum()
    weights = border / total if total > 0.0 else np.full(border.size, 1.0 / border.size)
    bins = rng.choice(border.size, size=size, p=weights)
    # a border in bin q separates bins <= q from bins > q: sample on both sides of the upper edge of q,
    # in bins q-3..q-1 below it and q+2..q+4 above it
    edge = segmentation.lower + (bins + 1.0) * segmentation.bin_width
    side = np.where(rng.random(size) < 0.5, -1.0, 1.0)
    return edge + side * rng.uniform(*BORDER_SPREAD_BINS, size=size) * segmentation.bin_width
