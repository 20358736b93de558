"""Choosing the next action: MaxCE (eq. 1-4, expected-KL form), minimum expected entropy, or random."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.belief import Belief, entropy_rows
from jointdep_core.candidates import candidate_configurations
from jointdep_core.errors import JointdepError

__all__ = ['COUNTS_REACHED_MOTIONS', 'DEFAULT_CANDIDATES', 'OBJECTIVES', 'STRATEGIES', 'Action', 'StrategyError',
           'choose_action',
           'answered', 'expect_motion_failures', 'motion_failure_probability', 'objective_from_locked',
           'score_candidates', 'scores_and_predictive']

# maxce is the paper's one-step MaxCE; maxce-plan plans short sequences of motions (planner.py)
STRATEGIES = ('maxce', 'entropy', 'random', 'maxce-plan')
# Strategies whose steps also count a motion that ran as evidence (its joint was free where it started); the
# others keep the paper's protocol, in which only queries and motions stopped by a lock are observations.
COUNTS_REACHED_MOTIONS = frozenset({'maxce-plan'})
OBJECTIVES = ('kl', 'cross_entropy')
DEFAULT_CANDIDATES = 4000
_TIE = 1e-12


class StrategyError(JointdepError):
    """An unknown strategy or objective was asked for."""


@dataclass(frozen=True)
class Action:
    """Move to `target` (all joints), then ask whether `query_joint` is locked there.

    `moved` names the joints whose target differs from the current position; `score` is the chosen
    candidate's objective: expected KL or cross-entropy [nat] for maxce, the same per motion of its
    plan for maxce-plan, expected posterior entropy [nat] for entropy (minimised), 0 for random. `plan`
    holds the motions (joint, target) the planner meant to make after this one (empty for one step).
    """

    target: dict[str, float]
    query_joint: str
    score: float
    moved: tuple[str, ...]
    plan: tuple[tuple[str, float], ...] = ()


def score_candidates(belief: Belief, configs: NDArray[np.float64], *, objective: str,
                     p_wrong: float = 0.0) -> NDArray[np.float64]:
    """Score of every (configuration, queried joint) pair as a (K, N) array, all in one pass.

    `kl`: E_l[KL(P_t(D^j) || P_t+1(D^j | l))]; `cross_entropy`: E_l[H[P_t(D^j); P_t+1(D^j | l)]] (the
    literal eq. 1, = kl + H(P_t(D^j))); `expected_entropy`: E_l[H(P_t+1(D^j | l))]. The answer l is
    flipped with probability `p_wrong`. When the candidates each move one joint from row 0 (as
    `candidate_configurations` makes them), only the columns holding the moved joint are recomputed,
    once per bin its target falls in (`Belief.moved_locked`); the result is the same up to rounding
    (measured <= 5e-16).
    """
    return scores_and_predictive(belief, configs, objective=objective, p_wrong=p_wrong)[0]


def scores_and_predictive(belief: Belief, configs: NDArray[np.float64], *, objective: str,
                          p_wrong: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """`score_candidates`' (K, N) scores and the predictive P(answer locked) (K, N) they were computed from."""
    if objective not in (*OBJECTIVES, 'expected_entropy'):
        raise StrategyError(f"objective: {objective!r} is not one of {', '.join(OBJECTIVES)}, expected_entropy")
    if not 0.0 <= p_wrong < 0.5:
        raise StrategyError(f'p_wrong: must lie in [0, 0.5), got {p_wrong!r}')
    configs = np.asarray(configs, dtype=np.float64)
    if configs.ndim == 2 and configs.shape[0] > 1:
        moved = configs != configs[0]
        if np.all(moved.sum(axis=1) <= 1):
            return _score_one_joint_moves(belief, configs, moved, objective=objective, p_wrong=p_wrong)
    locked, posterior = answered(belief.hypothesis_locked(configs), p_wrong), belief.posterior_matrix()
    return objective_from_locked(locked, posterior, objective), np.einsum('kjh,jh->kj', locked, posterior)


def objective_from_locked(locked: NDArray[np.float64], posterior: NDArray[np.float64],
                          objective: str) -> NDArray[np.float64]:
    """`score_candidates`' (K, N) scores from P(answer locked | D^j = h) (K, N, H) and the posterior (N, H)."""
    p_locked = np.einsum('kjh,jh->kj', locked, posterior)      # predictive P(l = 1)
    outcome = np.stack([1.0 - p_locked, p_locked])             # (2, K, N)
    per_hypothesis = np.stack([1.0 - locked, locked])          # (2, K, N, H)
    prior_entropy = entropy_rows(posterior)[None, :]
    predictive_entropy = entropy_rows(np.moveaxis(outcome, 0, -1))
    if objective == 'expected_entropy':
        noise = np.einsum('kjh,jh->kj', entropy_rows(np.moveaxis(per_hypothesis, 0, -1)), posterior)
        return prior_entropy + noise - predictive_entropy
    expected_log = np.einsum('lkjh,jh->lkj', np.log(per_hypothesis), posterior)
    kl = -predictive_entropy - (outcome * expected_log).sum(axis=0)
    return kl + prior_entropy if objective == 'cross_entropy' else kl


def answered(locked: NDArray[np.float64], p_wrong: float) -> NDArray[np.float64]:
    """P(answer locked) from P(truly locked) when answers are flipped with probability `p_wrong`."""
    return locked if p_wrong == 0.0 else (1.0 - p_wrong) * locked + p_wrong * (1.0 - locked)


def truly_locked(answer_locked: NDArray[np.float64], p_wrong: float) -> NDArray[np.float64]:
    """P(truly locked) from P(answer locked): the inverse of `answered`."""
    return answer_locked if p_wrong == 0.0 else (answer_locked - p_wrong) / (1.0 - 2.0 * p_wrong)


def _moments(locked: NDArray[np.float64]) -> NDArray[np.float64]:
    """P(locked), log P(unlocked), log P(locked) and the binary entropy, stacked on a new first axis of length 4."""
    log_unlocked, log_locked = np.log(1.0 - locked), np.log(locked)
    entropy = -(locked * log_locked + (1.0 - locked) * log_unlocked)
    return np.stack([locked, log_unlocked, log_locked, entropy])


def _first_of_each(values: NDArray[np.intp], size: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """For small non-negative integers below `size`: where each distinct value first occurs, and each
    element's index among the distinct values (np.unique's return_index / return_inverse, by counting)."""
    present = np.zeros(size, dtype=bool)
    present[values] = True
    rank = np.cumsum(present) - 1
    first = np.full(size, values.size, dtype=np.intp)
    np.minimum.at(first, values, np.arange(values.size))
    return first[present], rank[values]


def _score_one_joint_moves(belief: Belief, configs: NDArray[np.float64], moved: NDArray[np.bool_], *,
                           objective: str, p_wrong: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """`scores_and_predictive` for rows that move at most one joint from row 0.

    The posterior-weighted sums over hypotheses (predictive, expected log-likelihoods, expected
    noise entropy) are split into the columns without the moved joint m, whose values are those of
    row 0, and the columns containing m; each (m, bin of its target) is scored once, since every value
    depends on the target only through its bin.
    """
    hypotheses = belief.hypotheses
    posterior = belief.posterior_matrix()                                     # (N, H)
    count = len(belief.names)
    base = answered(belief.hypothesis_locked(configs[:1])[0], p_wrong)       # (N, H)
    weighted = _moments(base) * posterior[None]                               # (4, N, H)
    # rows with the same moved joint and target bin score alike: score each such group once.
    # Group 0 is every row that moves nothing (row 0's sums).
    groups = [weighted.sum(axis=-1)[:, None, :]]                               # (4, 1, N) each
    group_of_row = np.zeros(configs.shape[0], dtype=np.intp)
    offset = 1
    joint_moved = np.where(moved.any(axis=1), moved.argmax(axis=1), -1)
    order = np.argsort(joint_moved, kind='stable')
    starts = np.searchsorted(joint_moved[order], np.arange(count + 1))
    for joint in range(count):
        rows = order[starts[joint]:starts[joint + 1]]
        if not rows.size:
            continue
        columns = hypotheses.containing(joint)
        without = weighted.copy()
        without[..., columns] = 0.0
        segmentation = belief.segmentation(belief.names[joint])
        first, inverse = _first_of_each(segmentation.bin_of(configs[rows, joint]), segmentation.bins)
        fresh = answered(belief.moved_locked(configs[0], joint, configs[rows[first], joint]), p_wrong)
        fresh_sums = (_moments(fresh) * posterior[None, None, :, columns]).sum(axis=-1)        # (4, bins, N)
        groups.append(without.sum(axis=-1)[:, None] + fresh_sums)
        group_of_row[rows] = offset + inverse
        offset += first.size
    totals = np.concatenate(groups, axis=1)                                    # (4, groups, N)
    outcome = np.stack([1.0 - totals[0], totals[0]])
    prior_entropy = entropy_rows(posterior)[None, :]
    predictive_entropy = entropy_rows(np.moveaxis(outcome, 0, -1))
    if objective == 'expected_entropy':
        scores = prior_entropy + totals[3] - predictive_entropy
    else:
        kl = -predictive_entropy - (outcome * totals[1:3]).sum(axis=0)
        scores = kl + prior_entropy if objective == 'cross_entropy' else kl
    return scores[group_of_row], totals[0][group_of_row]


def motion_failure_probability(belief: Belief, configs: NDArray[np.float64]) -> NDArray[np.float64]:
    """P(the motion to each row fails) as a (K,) array: the moved joint of a one-joint move is locked now.

    Row 0 of `configs` is the current configuration; it and every row that moves nothing cannot fail.
    """
    current = configs[0]
    moved = configs != current[None, :]
    locked_now = np.einsum('jh,jh->j', belief.hypothesis_locked(current[None, :])[0], belief.posterior_matrix())
    return np.where(moved.any(axis=1), locked_now[moved.argmax(axis=1)], 0.0)


def expect_motion_failures(belief: Belief, configs: NDArray[np.float64],
                           scores: NDArray[np.float64]) -> NDArray[np.float64]:
    """Scores of one-joint moves weighted by whether the move can happen, as a (K, N) array.

    Row 0 of `configs` is the current configuration. A candidate that moves joint m reaches its
    target only if m is unlocked now; otherwise the query is answered where the robot stands, which
    is worth row 0's score. So each row becomes (1 - P(m locked now)) * its score + P(m locked now) *
    row 0's. Without this a planner keeps choosing targets behind a lock it already believes in.
    """
    p_fail = motion_failure_probability(belief, configs)[:, None]
    return (1.0 - p_fail) * scores + p_fail * scores[0][None, :]


def choose_action(belief: Belief, current_config: Mapping[str, float], *, strategy: str,
                  rng: np.random.Generator, candidates: int = DEFAULT_CANDIDATES, objective: str = 'kl',
                  p_wrong: float = 0.0) -> Action:
    """The next action of `strategy` among `candidates` configurations; ties are broken with `rng`.

    `p_wrong` is the probability that the coming answer will be flipped (see `score_candidates`).
    """
    if strategy not in STRATEGIES:
        raise StrategyError(f"strategy: {strategy!r} is not one of {', '.join(STRATEGIES)}")
    if objective not in OBJECTIVES:
        raise StrategyError(f"objective: {objective!r} is not one of {', '.join(OBJECTIVES)}")
    current = belief.config_vector(current_config)
    if strategy == 'maxce-plan':
        from jointdep_core.planner import plan_choice     # the planner builds on this module's scores
        planned = plan_choice(belief, current, rng=rng, candidates=candidates, objective=objective, p_wrong=p_wrong)
        return _action(belief, current, planned.target, planned.query, planned.score,
                       tuple((belief.names[joint], float(target)) for joint, target in planned.rest))
    configs = candidate_configurations(belief, current, count=candidates, rng=rng)
    if strategy == 'random':
        row, column = int(rng.integers(configs.shape[0])), int(rng.integers(len(belief.names)))
        score = 0.0
    else:
        scores = expect_motion_failures(belief, configs, score_candidates(
            belief, configs, objective=objective if strategy == 'maxce' else 'expected_entropy',
            p_wrong=p_wrong))
        gain = scores if strategy == 'maxce' else -scores
        best = gain.max()
        ties = np.flatnonzero(gain.ravel() >= best - _TIE * max(1.0, abs(best)))
        flat_row, flat_column = np.unravel_index(int(rng.choice(ties)), gain.shape)
        row, column = int(flat_row), int(flat_column)
        score = float(scores[row, column])
    return _action(belief, current, configs[row], column, score, ())


def _action(belief: Belief, current: NDArray[np.float64], target: NDArray[np.float64], column: int, score: float,
            plan: tuple[tuple[str, float], ...]) -> Action:
    """The Action moving from `current` to `target` and querying joint `column`."""
    moved = tuple(name for name, before, after in zip(belief.names, current, target) if after != before)
    return Action({name: float(value) for name, value in zip(belief.names, target)}, belief.names[int(column)], score,
                  moved, plan)
