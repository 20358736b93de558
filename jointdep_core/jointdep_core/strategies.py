"""Choosing the next action: MaxCE (eq. 1-4, expected-KL form), minimum expected entropy, or random."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.belief import Belief, entropy_rows
from jointdep_core.candidates import candidate_configurations
from jointdep_core.errors import JointdepError

__all__ = ['DEFAULT_CANDIDATES', 'OBJECTIVES', 'STRATEGIES', 'Action', 'StrategyError', 'choose_action',
           'expect_motion_failures', 'score_candidates']

STRATEGIES = ('maxce', 'entropy', 'random')
OBJECTIVES = ('kl', 'cross_entropy')
DEFAULT_CANDIDATES = 4000
_TIE = 1e-12


class StrategyError(JointdepError):
    """An unknown strategy or objective was asked for."""


@dataclass(frozen=True)
class Action:
    """Move to `target` (all joints), then ask whether `query_joint` is locked there.

    `moved` names the joints whose target differs from the current position; `score` is the chosen
    candidate's objective: expected KL or cross-entropy [nat] for maxce, expected posterior entropy
    [nat] for entropy (minimised), 0 for random.
    """

    target: dict[str, float]
    query_joint: str
    score: float
    moved: tuple[str, ...]


def score_candidates(belief: Belief, configs: NDArray[np.float64], *, objective: str) -> NDArray[np.float64]:
    """Score of every (configuration, queried joint) pair as a (K, N) array, all in one pass.

    `kl`: E_l[KL(P_t(D^j) || P_t+1(D^j | l))]; `cross_entropy`: E_l[H[P_t(D^j); P_t+1(D^j | l)]] (the
    literal eq. 1, = kl + H(P_t(D^j))); `expected_entropy`: E_l[H(P_t+1(D^j | l))].
    """
    if objective not in (*OBJECTIVES, 'expected_entropy'):
        raise StrategyError(f"objective: {objective!r} is not one of {', '.join(OBJECTIVES)}, expected_entropy")
    locked = belief.hypothesis_locked(configs)                 # (K, N, N + 1)
    posterior = belief.posterior_matrix()                      # (N, N + 1)
    p_locked = np.einsum('kjh,jh->kj', locked, posterior)      # predictive P(l = 1)
    outcome = np.stack([1.0 - p_locked, p_locked])             # (2, K, N)
    per_hypothesis = np.stack([1.0 - locked, locked])          # (2, K, N, N + 1)
    prior_entropy = entropy_rows(posterior)[None, :]
    predictive_entropy = entropy_rows(np.moveaxis(outcome, 0, -1))
    if objective == 'expected_entropy':
        noise = np.einsum('kjh,jh->kj', entropy_rows(np.moveaxis(per_hypothesis, 0, -1)), posterior)
        return prior_entropy + noise - predictive_entropy
    expected_log = np.einsum('lkjh,jh->lkj', np.log(per_hypothesis), posterior)
    kl = -predictive_entropy - (outcome * expected_log).sum(axis=0)
    return kl + prior_entropy if objective == 'cross_entropy' else kl


def expect_motion_failures(belief: Belief, configs: NDArray[np.float64],
                           scores: NDArray[np.float64]) -> NDArray[np.float64]:
    """Scores of one-joint moves weighted by whether the move can happen, as a (K, N) array.

    Row 0 of `configs` is the current configuration. A candidate that moves joint m reaches its
    target only if m is unlocked now; otherwise the query is answered where the robot stands, which
    is worth row 0's score. So each row becomes (1 - P(m locked now)) * its score + P(m locked now) *
    row 0's. Without this a planner keeps choosing targets behind a lock it already believes in.
    """
    current = configs[0]
    moved = configs != current[None, :]
    locked_now = np.einsum('jh,jh->j', belief.hypothesis_locked(current[None, :])[0], belief.posterior_matrix())
    p_fail = np.where(moved.any(axis=1), locked_now[moved.argmax(axis=1)], 0.0)[:, None]
    return (1.0 - p_fail) * scores + p_fail * scores[0][None, :]


def choose_action(belief: Belief, current_config: Mapping[str, float], *, strategy: str,
                  rng: np.random.Generator, candidates: int = DEFAULT_CANDIDATES, objective: str = 'kl') -> Action:
    """The next action of `strategy` among `candidates` configurations; ties are broken with `rng`."""
    if strategy not in STRATEGIES:
        raise StrategyError(f"strategy: {strategy!r} is not one of {', '.join(STRATEGIES)}")
    if objective not in OBJECTIVES:
        raise StrategyError(f"objective: {objective!r} is not one of {', '.join(OBJECTIVES)}")
    current = belief.config_vector(current_config)
    configs = candidate_configurations(belief, current, count=candidates, rng=rng)
    if strategy == 'random':
        row, column = int(rng.integers(configs.shape[0])), int(rng.integers(len(belief.names)))
        score = 0.0
    else:
        scores = expect_motion_failures(belief, configs, score_candidates(
            belief, configs, objective=objective if strategy == 'maxce' else 'expected_entropy'))
        gain = scores if strategy == 'maxce' else -scores
        best = gain.max()
        ties = np.flatnonzero(gain.ravel() >= best - _TIE * max(1.0, abs(best)))
        flat_row, flat_column = np.unravel_index(int(rng.choice(ties)), gain.shape)
        row, column = int(flat_row), int(flat_column)
        score = float(scores[row, column])
    target = configs[row]
    moved = tuple(name for name, before, after in zip(belief.names, current, target) if after != before)
    return Action({name: float(value) for name, value in zip(belief.names, target)},
                  belief.names[int(column)], score, moved)
