"""The dependency prior of paper eq. 9: mostly independent, otherwise a nearby joint is the master."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError

__all__ = ['INDEPENDENT_PRIOR', 'PriorError', 'dependency_prior']

INDEPENDENT_PRIOR = 0.7


class PriorError(JointdepError):
    """The joint positions or the independence probability cannot give a prior."""


def dependency_prior(positions: NDArray[np.float64], *,
                     independent: float = INDEPENDENT_PRIOR) -> NDArray[np.float64]:
    """P(D^j = i) as an (N, N + 1) array: row j, column i < N the master i, column N independence.

    Masters share 1 - `independent` in proportion to 1 / distance; self-dependency is exactly zero.
    With a single joint there is no possible master and independence gets probability one.
    """
    points = np.asarray(positions, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] == 0:
        raise PriorError(f'joint positions: expected an (N, 3) array with N >= 1, got shape {points.shape}')
    if not np.all(np.isfinite(points)):
        raise PriorError('joint positions: must be finite')
    if not 0.0 < independent < 1.0:
        raise PriorError(f'independent prior: must lie in (0, 1), got {independent}')
    count = points.shape[0]
    prior = np.zeros((count, count + 1))
    if count == 1:
        prior[0, 1] = 1.0
        return prior
    distance = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    off_diagonal = ~np.eye(count, dtype=bool)
    if np.any(distance[off_diagonal] <= 0.0):
        raise PriorError('joint positions: two joints share a position, so 1 / distance is undefined')
    closeness = np.where(off_diagonal, 1.0 / np.where(off_diagonal, distance, 1.0), 0.0)
    prior[:, :count] = (1.0 - independent) * closeness / closeness.sum(axis=1, keepdims=True)
    prior[:, count] = independent
    return prior
