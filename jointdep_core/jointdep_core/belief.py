"""The posterior over every joint's master set, D^j, from locking observations (paper eq. 5-9, extended)."""

from __future__ import annotations

import copy
import math
from collections.abc import Collection, Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError
from jointdep_core.hypotheses import (INDEPENDENT, MAX_MASTERS, Hypotheses, HypothesisError, format_candidate,
                                      parse_candidate)
from jointdep_core.observations import Observation
from jointdep_core.prior import EXTRA_MASTER_PENALTY, INDEPENDENT_PRIOR, master_set_prior
from jointdep_core.segments import Segmentation
from jointdep_core.world_types import Joint, World

__all__ = ['BASELINE_BORDER_PROBABILITY', 'DEFAULT_ALPHA', 'DEFAULT_INDEPENDENT_ALPHA', 'DEFAULT_MAX_MASTERS',
           'INDEPENDENT', 'PRISMATIC_BIN_WIDTH', 'REVOLUTE_BIN_WIDTH', 'Belief', 'BeliefError',
           'classification_correct', 'entropy_rows']

DEFAULT_MAX_MASTERS = MAX_MASTERS
REVOLUTE_BIN_WIDTH = math.radians(1.0)
PRISMATIC_BIN_WIDTH = 0.005
BASELINE_BORDER_PROBABILITY = 0.05
# Dirichlet parameters (unlocked, locked) of a master set's segment cells: locks are deterministic, so a
# segment is almost surely locked or almost surely free; unreliable answers are modelled by p_wrong.
DEFAULT_ALPHA = (0.003, 0.003)
# ... and of the single cell under independence: a joint with no master is free (one that never moves
# is no joint to explore), so an independent joint seen locked is all but ruled out.
DEFAULT_INDEPENDENT_ALPHA = (1.0, 0.001)
_MAX_BORDER = 1.0 - 1e-12        # a certain border still leaves a weight of 1e-12, keeping logs finite
_CHUNK = 1 << 20                 # elements of the per-candidate pair-weight block computed at once


class BeliefError(JointdepError):
    """A belief was set up or queried with something it does not know (joint, setting, configuration)."""


class Belief:
    """P(D^j | observations) for every joint j: no master (independent), one master, or a pair of masters.

    Hypothesis columns (see `Hypotheses`): the joints in world order as single masters, with
    `max_masters` 2 the unordered pairs, then independence. Under D^j = {i} the observations of joint
    j are a sequential Dirichlet-multinomial whose counts are weighted by the probability w_i(x, y)
    that positions x, y of joint i lie in one segment (eq. 6); a border in bin q separates the bins
    <= q from the bins > q, so w_i(x, y) = prod over bins q from bin(x) up to but not including bin(y)
    of (1 - b_i[q]). Under a pair {a, b} the weight is w_a(x_a, y_a) * w_b(x_b, y_b): one
    Dirichlet-multinomial per pair of segments, so any locking rule over the two masters' segments
    can be learned. Under independence every weight is one.

    An answer that is wrong with probability p (`Observation.p_wrong`) has the likelihood
    (1 - p) pred(l) + p pred(1 - l) under each hypothesis, pred being the predictive of the true
    state; it then counts as a soft observation: locked with the weight P(true state locked | answer,
    earlier answers, hypothesis), unlocked with the rest. Because the predictive is linear in the
    (latent) counts, this is exact whenever the soft weights of the earlier answers are their
    posteriors given every answer before the one predicted: so the likelihood is exact when only
    the last two answers of each joint can be wrong, and the predictive (`hypothesis_locked`) when
    only the newest one can; otherwise earlier soft weights are filtered, not smoothed (they are not
    revised by later answers). With every p = 0 this is the plain model, computed by the same code.

    Single masters and independence keep their weighted locked / unlocked counts for every bin, so
    adding an observation costs O(N x bins); pairs keep, per observation, the cumulative border
    cost of every joint at its bin and the soft locked weight under every pair, and build a pair
    weight as the product of the two masters' weights when needed: O(M_j x pairs) per added
    observation and per candidate, memory O(M x pairs) instead of bins^2 per pair.
    """

    def __init__(self, world: World | Sequence[Joint], *,
                 segmentations: Mapping[str, Segmentation] | None = None,
                 use_changepoints: bool = True,
                 alpha: tuple[float, float] = DEFAULT_ALPHA,
                 independent_alpha: tuple[float, float] = DEFAULT_INDEPENDENT_ALPHA,
                 max_masters: int = DEFAULT_MAX_MASTERS,
                 extra_master_penalty: float = EXTRA_MASTER_PENALTY,
                 revolute_bin_width: float = REVOLUTE_BIN_WIDTH,
                 prismatic_bin_width: float = PRISMATIC_BIN_WIDTH,
                 baseline_border_probability: float = BASELINE_BORDER_PROBABILITY,
                 independent_prior: float = INDEPENDENT_PRIOR) -> None:
        """Start from the prior; `segmentations` (joint -> border probabilities) are used only with
        `use_changepoints`, every other joint gets the constant `baseline_border_probability` per bin.

        `max_masters` 1 is the paper's model (one master or none), 2 adds the pairs of masters, each
        extra master weighted by `extra_master_penalty` in the prior (see `master_set_prior`).
        """
        joints = tuple(world.joints if isinstance(world, World) else world)
        if not joints:
            raise BeliefError('joints: a belief needs at least one joint')
        names = tuple(joint.name for joint in joints)
        if len(set(names)) != len(names):
            raise BeliefError(f'joints: names must be unique, got {", ".join(names)}')
        for label, pair in (('alpha', alpha), ('independent_alpha', independent_alpha)):
            if len(pair) != 2 or not all(math.isfinite(a) and a > 0.0 for a in pair):
                raise BeliefError(f'{label}: need two positive finite Dirichlet parameters, got {pair!r}')
        for label, width in (('revolute_bin_width', revolute_bin_width),
                             ('prismatic_bin_width', prismatic_bin_width)):
            if not (math.isfinite(width) and width > 0.0):
                raise BeliefError(f'{label}: must be positive, got {width}')
        if not 0.0 <= baseline_border_probability < 1.0:
            raise BeliefError(f'baseline_border_probability: must lie in [0, 1), got {baseline_border_probability}')
        if not 0.0 < extra_master_penalty <= 1.0:
            raise BeliefError(f'extra_master_penalty: must lie in (0, 1], got {extra_master_penalty}')
        try:
            self._hypotheses = Hypotheses(names, max_masters)
        except HypothesisError as exc:
            raise BeliefError(str(exc)) from exc
        self._joints = joints
        self._names = names
        self._index = {name: index for index, name in enumerate(names)}
        self._alpha = np.array(alpha, dtype=np.float64)
        # (2, N + 1): the Dirichlet parameters of every single-master column, then of independence
        self._single_alpha = np.column_stack([np.tile(self._alpha[:, None], len(names)),
                                              np.array(independent_alpha, dtype=np.float64)])
        self._use_changepoints = bool(use_changepoints)
        count = len(names)
        self._prior = master_set_prior(np.array([joint.position for joint in joints]), self._hypotheses.pairs,
                                       independent=independent_prior, extra_master_penalty=extra_master_penalty)
        with np.errstate(divide='ignore'):
            self._log_prior = np.log(self._prior)
        # columns of the single masters and independence, and per joint the pairs it can have
        self._single_columns = np.append(np.arange(count), self._hypotheses.independent)
        self._pair_index = [self._hypotheses.pairs_without(joint) for joint in range(count)]
        self._baseline = {
            joint.name: Segmentation.constant(
                joint.name, joint.lower, joint.upper,
                revolute_bin_width if joint.type == 'revolute' else prismatic_bin_width,
                baseline_border_probability)
            for joint in joints}
        self._segmentations = dict(self._baseline)
        self._observations: list[Observation] = []
        self._configs: list[NDArray[np.float64]] = []
        if segmentations and self._use_changepoints:
            for segmentation in segmentations.values():
                self._check_segmentation(segmentation)
                self._segmentations[segmentation.joint] = self._in_use(segmentation)
        self._rebuild()

    # --- what the belief is about -------------------------------------------------------------
    @property
    def names(self) -> tuple[str, ...]:
        """Joint names; also the order of configuration vectors and hypothesis columns."""
        return self._names

    @property
    def joints(self) -> tuple[Joint, ...]:
        """The joints, world order."""
        return self._joints

    @property
    def observations(self) -> tuple[Observation, ...]:
        """Every observation added, in order."""
        return tuple(self._observations)

    @property
    def use_changepoints(self) -> bool:
        """Whether segmentations from change-point detection replace the constant baseline."""
        return self._use_changepoints

    @property
    def alpha(self) -> tuple[float, float]:
        """Dirichlet parameters (unlocked, locked)."""
        return (float(self._alpha[0]), float(self._alpha[1]))

    @property
    def independent_alpha(self) -> tuple[float, float]:
        """Dirichlet parameters (unlocked, locked) of the locking state under independence."""
        return (float(self._single_alpha[0, -1]), float(self._single_alpha[1, -1]))

    @property
    def max_masters(self) -> int:
        """The largest master set the belief considers (1: the paper's model)."""
        return self._hypotheses.max_masters

    @property
    def hypotheses(self) -> Hypotheses:
        """The hypothesis columns of `prior`, `posterior_matrix` and `hypothesis_locked`."""
        return self._hypotheses

    @property
    def prior(self) -> NDArray[np.float64]:
        """The prior as an (N, H) array, rows the joints, columns as `hypotheses` (eq. 9 when max_masters is 1)."""
        return self._prior.copy()

    def index(self, joint: str) -> int:
        """Position of `joint` in `names`."""
        try:
            return self._index[joint]
        except KeyError:
            raise BeliefError(f'unknown joint {joint!r}; known joints: {", ".join(self._names)}') from None

    def config_vector(self, config: Mapping[str, float]) -> NDArray[np.float64]:
        """Positions of all joints in `names` order from a name -> position mapping (extra names ignored)."""
        missing = [name for name in self._names if name not in config]
        if missing:
            raise BeliefError(f'configuration: lacks the position of {", ".join(missing)}')
        vector = np.array([float(config[name]) for name in self._names])
        if not np.all(np.isfinite(vector)):
            raise BeliefError(f'configuration: positions must be finite, got {dict(zip(self._names, vector))}')
        return vector

    def segmentation(self, joint: str) -> Segmentation:
        """The border probabilities currently used for `joint`."""
        return self._segmentations[self._names[self.index(joint)]]

    def learned(self, joint: str) -> bool:
        """Whether the borders of `joint` come from change-point detection rather than the constant baseline."""
        name = self._names[self.index(joint)]
        return self._segmentations[name] is not self._baseline[name]

    # --- updating ------------------------------------------------------------------------------
    def add(self, observation: Observation) -> None:
        """Condition on one observation in O(N x bins + M_j x pairs)."""
        joint = self.index(observation.joint)
        config = self.config_vector(observation.positions)
        self._accumulate(joint, config, observation.locked, observation.p_wrong)
        self._observations.append(observation)
        self._configs.append(config)

    def extend(self, observations: Iterable[Observation]) -> None:
        """Add observations in order."""
        for observation in observations:
            self.add(observation)

    def copy(self) -> Belief:
        """An independent belief with the same settings, segmentations and observations (for look-ahead)."""
        clone = copy.copy(self)
        clone._observations = list(self._observations)
        clone._configs = list(self._configs)
        clone._segmentations = dict(self._segmentations)
        for name in ('_weights', '_counts', '_log_likelihood', '_slave', '_seen', '_shares'):
            setattr(clone, name, getattr(self, name).copy())
        return clone

    def set_segmentation(self, segmentation: Segmentation) -> None:
        """Use new border probabilities for one joint (a change-point update) and re-derive the posterior.

        Ignored when the belief was built with `use_changepoints=False` (the constant baseline stays).
        """
        self._check_segmentation(segmentation)
        if not self._use_changepoints:
            return
        self._segmentations[segmentation.joint] = self._in_use(segmentation)
        self._rebuild()

    # --- reading -------------------------------------------------------------------------------
    def posterior_matrix(self) -> NDArray[np.float64]:
        """P(D^j = h | data) as an (N, H) array laid out like `prior`."""
        log_post = self._log_prior + self._log_likelihood
        log_post -= log_post.max(axis=1, keepdims=True)
        post = np.exp(log_post)
        return post / post.sum(axis=1, keepdims=True)

    def posterior(self, joint: str) -> dict[str, float]:
        """Probability of each master set of `joint` by candidate name: single masters, pairs, 'independent'."""
        row = self.index(joint)
        post = self.posterior_matrix()[row]
        return {self._hypotheses.label(int(column)): float(post[column])
                for column in np.flatnonzero(self._hypotheses.possible(row))}

    def posteriors(self) -> dict[str, dict[str, float]]:
        """`posterior` of every joint."""
        return {name: self.posterior(name) for name in self._names}

    def entropies(self) -> NDArray[np.float64]:
        """Entropy [nat] of every joint's posterior, `names` order."""
        return entropy_rows(self.posterior_matrix())

    def entropy(self, joint: str) -> float:
        """Entropy [nat] of the posterior of `joint`."""
        return float(self.entropies()[self.index(joint)])

    def entropy_sum(self) -> float:
        """Sum of the posterior entropies [nat] of all joints (the paper's Fig. 5 measure)."""
        return float(self.entropies().sum())

    def hypothesis_locked(self, configs: NDArray[np.float64]) -> NDArray[np.float64]:
        """P(joint j locked at config k | D^j = h) as a (K, N, H) array for configs of shape (K, N).

        Columns a row's joint cannot have (itself, pairs containing it) hold a finite placeholder.
        """
        points = self._check_configs(configs)
        bins = self._bins(points)
        rows = np.arange(len(self._names))
        count = points.shape[0]
        # one flat gather of both states: _weights[state, j, i, bins[k, i]] for every (k, j, i)
        cell = (rows[:, None] * rows.size + rows[None, :])[None, :, :] * self._weights.shape[3] + bins[:, None, :]
        unlocked, locked = self._weights.reshape(2, -1)[:, cell]
        singles = np.empty((count, rows.size, rows.size + 1))
        singles[:, :, :-1] = (self._alpha[1] + locked) / (self._alpha.sum() + locked + unlocked)
        independent = self._single_alpha[:, -1]
        singles[:, :, -1] = ((independent[1] + self._counts[:, 1])
                             / (independent.sum() + self._counts[:, 1] + self._counts[:, 0]))[None, :]
        if self._hypotheses.pairs.shape[0] == 0:
            return singles
        pair_locked = np.full((count, rows.size, self._hypotheses.pairs.shape[0]), self._alpha[1] / self._alpha.sum())
        here = self._cumulative[rows[None, :], bins]
        for joint, index in enumerate(self._pair_index):
            if index.size:
                pair_locked[:, joint, index] = self._pair_predictive(joint, here)[1]
        return np.concatenate([singles[:, :, :-1], pair_locked, singles[:, :, -1:]], axis=2)

    def moved_locked(self, current: NDArray[np.float64], joint: int,
                     positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """`hypothesis_locked` at `current` with joint `joint` moved to each of `positions`, only for the
        columns `hypotheses.containing(joint)` (the others keep their value at `current`): (R, N, C)."""
        point = self._check_configs(np.asarray(current, dtype=np.float64)[None, :])[0]
        targets = np.asarray(positions, dtype=np.float64).reshape(-1)
        if not np.all(np.isfinite(targets)):
            raise BeliefError('positions: must be finite')
        rows = np.arange(len(self._names))
        moved_bins = self._segmentations[self._names[joint]].bin_of(targets)
        columns = self._hypotheses.containing(joint)
        counts = self._weights[:, :, joint, moved_bins]                                  # (2, N, R)
        result = np.full((targets.size, rows.size, columns.size), self._alpha[1] / self._alpha.sum())
        result[:, :, 0] = ((self._alpha[1] + counts[1]) / (self._alpha.sum() + counts[0] + counts[1])).T
        if columns.size == 1 or not self._slave.size:
            return result
        # partner b of each pair column (joint, b), and that pair's index among all pairs
        pair_index = columns[1:] - rows.size
        partners = np.where(self._hypotheses.pairs[pair_index, 0] == joint, self._hypotheses.pairs[pair_index, 1],
                            self._hypotheses.pairs[pair_index, 0])
        here = self._cumulative[rows, self._bins(point[None, :])[0]]
        order = np.argsort(self._slave, kind='stable')
        slaves, starts = np.unique(self._slave[order], return_index=True)
        seen = self._seen[order]
        near = np.exp(-np.abs(here[partners] - seen[:, partners]))                         # (M, B)
        row_weight = np.exp(-np.abs(self._cumulative[joint, moved_bins][:, None] - seen[None, :, joint]))
        weight = row_weight[:, :, None] * near[None, :, :]                                   # (R, M, B)
        total = np.add.reduceat(weight, starts, axis=1)                                      # (R, slaves, B)
        locked = np.add.reduceat(weight * self._shares[order][:, pair_index][None], starts, axis=1)
        result[:, slaves, 1:] = (self._alpha[1] + locked) / (self._alpha.sum() + total)
        return result

    def predict_locked(self, joint: str, configs: NDArray[np.float64]) -> NDArray[np.float64]:
        """P(`joint` locked) at each configuration (rows of a (K, N) array), mixed over its posterior."""
        row = self.index(joint)
        per_hypothesis = self.hypothesis_locked(configs)[:, row, :]
        return per_hypothesis @ self.posterior_matrix()[row]

    # --- internals -----------------------------------------------------------------------------
    def _in_use(self, segmentation: Segmentation) -> Segmentation:
        """`segmentation`, or the baseline where it is the baseline never learned from (no samples, the same
        borders: cpd_node's profile of a joint before its first motion), so `learned` is False for it, as in a
        belief that never got it (the planner's choices depend on `learned`)."""
        baseline = self._baseline[segmentation.joint]
        return baseline if segmentation.samples == 0 and segmentation.same_borders(baseline) else segmentation

    def _check_segmentation(self, segmentation: Segmentation) -> None:
        if segmentation.joint not in self._index:
            raise BeliefError(f'segmentation of unknown joint {segmentation.joint!r}; '
                              f'known joints: {", ".join(self._names)}')

    def _check_configs(self, configs: NDArray[np.float64]) -> NDArray[np.float64]:
        points = np.asarray(configs, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != len(self._names):
            raise BeliefError(f'configurations: expected shape (K, {len(self._names)}), got {points.shape}')
        if not np.all(np.isfinite(points)):
            raise BeliefError('configurations: positions must be finite')
        return points

    def _bins(self, points: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.stack([self._segmentations[name].bin_of(points[:, column])
                         for column, name in enumerate(self._names)], axis=1)

    def _rebuild(self) -> None:
        """Recompute the per-bin tables and likelihoods from the segmentations and all observations."""
        count = len(self._names)
        widest = max(segmentation.bins for segmentation in self._segmentations.values())
        # cumulative -log(1 - b) at the lower edge of every bin; padding at +inf gives weight 0
        self._cumulative = np.full((count, widest), np.inf)
        for column, name in enumerate(self._names):
            border = np.minimum(self._segmentations[name].border_probability, _MAX_BORDER)
            cost = -np.log1p(-border)
            self._cumulative[column, :cost.size] = np.concatenate([[0.0], np.cumsum(cost[:-1])])
        # _weights[state][j, i, q]: weighted count of joint j's observations in `state` seen from bin q of i
        self._weights = np.zeros((2, count, count, widest))
        self._counts = np.zeros((count, 2))
        self._log_likelihood = np.zeros((count, self._hypotheses.count))
        # one row per observation: its joint, the cumulative cost of every joint at its bin, and its soft
        # locked weight under every pair (0 under the pairs its joint cannot have)
        self._slave = np.zeros(0, dtype=np.intp)
        self._seen = np.zeros((0, count))
        self._shares = np.zeros((0, self._hypotheses.pairs.shape[0]))
        for observation, config in zip(self._observations, self._configs):
            self._accumulate(self._index[observation.joint], config, observation.locked, observation.p_wrong)

    def _accumulate(self, joint: int, config: NDArray[np.float64], locked: bool, p_wrong: float) -> None:
        state = int(locked)
        rows = np.arange(len(self._names))
        bins = self._bins(config[None, :])[0]
        here = self._cumulative[rows, bins]
        near = np.exp(-np.abs(self._cumulative - here[:, None]))
        if p_wrong == 0.0:
            same = np.append(self._weights[state, joint, rows, bins], self._counts[joint, state])
            total = np.append(self._weights[:, joint, rows, bins].sum(axis=0), self._counts[joint].sum())
            self._log_likelihood[joint, self._single_columns] += np.log(
                (self._single_alpha[state] + same) / (self._single_alpha.sum(axis=0) + total))
            self._weights[state, joint] += near
            self._counts[joint, state] += 1.0
        else:
            counts = np.concatenate([self._weights[:, joint, rows, bins], self._counts[joint][:, None]], axis=1)
            predictive = (self._single_alpha + counts) / (self._single_alpha.sum(axis=0) + counts.sum(axis=0))
            evidence, share = _noisy_answer(predictive[1], state, p_wrong)
            self._log_likelihood[joint, self._single_columns] += np.log(evidence)
            self._weights[1, joint] += share[:-1, None] * near
            self._weights[0, joint] += (1.0 - share[:-1, None]) * near
            self._counts[joint] += (1.0 - share[-1], share[-1])
        pairs = self._pair_index[joint]
        shares = np.zeros(self._hypotheses.pairs.shape[0])
        if pairs.size:
            p_locked = self._pair_predictive(joint, here[None, :])[1][0]
            evidence, shares[pairs] = _noisy_answer(p_locked, state, p_wrong)
            self._log_likelihood[joint, len(self._names) + pairs] += np.log(evidence)
        self._slave = np.append(self._slave, joint)
        self._seen = np.vstack([self._seen, here])
        self._shares = np.vstack([self._shares, shares])

    def _pair_predictive(self, joint: int,
                         here: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Total pair weight and P(locked) of joint j's next answer under each of its pairs, at points of
        cumulative border cost `here` (K, N): two (K, P_j) arrays.

        Points that differ from the first one in at most one joint m (the usual candidates) share the
        first point's weights for every pair without m; for the pairs with m the weight is the product
        of m's new weight row and the partner's shared one, a matrix product over the observations.
        """
        pairs = self._hypotheses.pairs[self._pair_index[joint]]
        mine = self._slave == joint
        seen, shares = self._seen[mine], self._shares[mine][:, self._pair_index[joint]]
        count = here.shape[0]
        total = np.zeros((count, pairs.shape[0]))
        locked = np.zeros((count, pairs.shape[0]))
        if seen.shape[0]:
            differs = here != here[0]
            simple = differs.sum(axis=1) <= 1
            near = np.exp(-np.abs(here[0] - seen))                                   # (M_j, N)
            weight = near[:, pairs[:, 0]] * near[:, pairs[:, 1]]                      # (M_j, P_j)
            total[simple] = weight.sum(axis=0)
            locked[simple] = (weight * shares).sum(axis=0)
            moved = np.where(simple & differs.any(axis=1), differs.argmax(axis=1), -1)
            for master in np.unique(moved[moved >= 0]):
                rows = np.flatnonzero(moved == master)
                holding = np.flatnonzero(np.any(pairs == master, axis=1))
                partner = np.where(pairs[holding, 0] == master, pairs[holding, 1], pairs[holding, 0])
                row_weight = np.exp(-np.abs(here[rows, master][:, None] - seen[None, :, master]))   # (R, M_j)
                partner_near = near[:, partner]
                total[rows[:, None], holding] = np.einsum('rs,sp->rp', row_weight, partner_near)
                locked[rows[:, None], holding] = np.einsum('rs,sp->rp', row_weight, partner_near * shares[:, holding])
            rest = np.flatnonzero(~simple)
            step = max(1, _CHUNK // (seen.shape[0] * max(pairs.shape[0], here.shape[1])))
            for start in range(0, rest.size, step):
                rows = rest[start:start + step]
                near_rows = np.exp(-np.abs(here[rows, None, :] - seen[None, :, :]))          # (k, M_j, N)
                weight_rows = near_rows[:, :, pairs[:, 0]] * near_rows[:, :, pairs[:, 1]]  # (k, M_j, P_j)
                total[rows] = weight_rows.sum(axis=1)
                locked[rows] = np.einsum('ksp,sp->kp', weight_rows, shares)
        return total, (self._alpha[1] + locked) / (self._alpha.sum() + total)


def _noisy_answer(p_locked: NDArray[np.float64], state: int,
                  p_wrong: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Likelihood of an answer `state` flipped with probability `p_wrong` given P(true state locked), and the
    posterior probability that the true state is locked (the answer's soft locked weight)."""
    answer = p_locked if state else 1.0 - p_locked
    kept = (1.0 - p_wrong) * answer
    flipped = p_wrong * (1.0 - answer)
    evidence = kept + flipped
    return evidence, (kept if state else flipped) / evidence


def entropy_rows(probabilities: NDArray[np.float64]) -> NDArray[np.float64]:
    """Entropy [nat] of each row of a probability array (0 log 0 = 0)."""
    safe = np.where(probabilities > 0.0, probabilities, 1.0)
    return -(probabilities * np.log(safe)).sum(axis=-1)


def classification_correct(belief: Belief, truth: Mapping[str, str | Collection[str] | None]) -> int:
    """How many joints have probability >= 0.5 on their true master set (None: independence), Sec. IV-C.

    A truth is None, a collection of master names, or a name: a joint's or a candidate name such as
    'a+b' or 'independent' (`World.truth_labels`). A set larger than the belief's `max_masters` cannot
    be found, so that joint counts as not correct.
    """
    correct = 0
    for joint in belief.names:
        if joint not in truth:
            raise BeliefError(f'truth: lacks the master of {joint!r}')
        master = truth[joint]
        if isinstance(master, str):
            members = frozenset([master]) if master in belief.names else parse_candidate(master) or frozenset()
        else:
            members = frozenset(master or ())
        if joint in members or not members <= set(belief.names):
            raise BeliefError(f'truth: master {master!r} of {joint!r} is not another joint of the belief')
        if len(members) <= belief.max_masters:
            correct += belief.posterior(joint)[format_candidate(members, belief.names)] >= 0.5
    return correct
