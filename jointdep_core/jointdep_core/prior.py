"""The dependency prior of paper eq. 9 (mostly independent, else a nearby master) and its extension to master sets."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError

__all__ = ['EXTRA_MASTER_PENALTY', 'INDEPENDENT_PRIOR', 'PriorError', 'dependency_prior', 'master_set_prior']

INDEPENDENT_PRIOR = 0.7
EXTRA_MASTER_PENALTY = 0.25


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


def master_set_prior(positions: NDArray[np.float64], pairs: NDArray[np.intp], *,
                     independent: float = INDEPENDENT_PRIOR,
                     extra_master_penalty: float = EXTRA_MASTER_PENALTY) -> NDArray[np.float64]:
    """P(D^j = S) over single masters, the master pairs `pairs` (P, 2) and independence, as an (N, N + P + 1) array.

    Independence keeps `independent`. The rest is shared by the master sets S in proportion to
    `extra_master_penalty` ** (|S| - 1) * prod over i in S of q_j(i), where q_j(i) = 1/d(i, j) / sum_k
    1/d(k, j) is eq. 9's distance prior normalised over the masters: a set is as likely as its members
    are near, and each extra master costs the factor `extra_master_penalty`. Since the pairs holding
    a master a add up to at most penalty x q_j(a), a single master keeps at least 1 / (1 + penalty)
    of the prior mass of its family, so a pair wins only when the data need both members. Without
    pairs (P = 0) this is `dependency_prior` exactly; a set containing j itself has prior zero.
    """
    single = dependency_prior(positions, independent=independent)
    pair_index = np.asarray(pairs, dtype=np.intp).reshape(-1, 2)
    if pair_index.shape[0] == 0:
        return single
    if not 0.0 < extra_master_penalty <= 1.0:
        raise PriorError(f'extra master penalty: must lie in (0, 1], got {extra_master_penalty}')
    count = single.shape[0]
    if np.any(pair_index < 0) or np.any(pair_index >= count) or np.any(pair_index[:, 0] == pair_index[:, 1]):
        raise PriorError(f'master pairs: need two different joints out of {count}, got {pair_index.tolist()}')
    share = single[:, :count] / (1.0 - independent)                  # q_j(i), zero on the diagonal
    pair_weight = extra_master_penalty * share[:, pair_index[:, 0]] * share[:, pair_index[:, 1]]
    normaliser = 1.0 + pair_weight.sum(axis=1, keepdims=True)
    masters = (1.0 - independent) * np.concatenate([share, pair_weight], axis=1) / normaliser
    return np.concatenate([masters, single[:, count:]], axis=1)
