"""The posterior over every joint's master, D^j, from locking observations (paper eq. 5-9)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError
from jointdep_core.observations import Observation
from jointdep_core.prior import INDEPENDENT_PRIOR, dependency_prior
from jointdep_core.segments import Segmentation
from jointdep_core.world_types import Joint, World

__all__ = ['BASELINE_BORDER_PROBABILITY', 'DEFAULT_ALPHA', 'INDEPENDENT', 'PRISMATIC_BIN_WIDTH', 'REVOLUTE_BIN_WIDTH',
           'Belief', 'BeliefError', 'classification_correct', 'entropy_rows']

INDEPENDENT = 'independent'
REVOLUTE_BIN_WIDTH = math.radians(1.0)
PRISMATIC_BIN_WIDTH = 0.005
BASELINE_BORDER_PROBABILITY = 0.05
DEFAULT_ALPHA = (0.1, 0.1)
_MAX_BORDER = 1.0 - 1e-12        # a certain border still leaves a weight of 1e-12, keeping logs finite


class BeliefError(JointdepError):
    """A belief was set up or queried with something it does not know (joint, setting, configuration)."""


class Belief:
    """P(D^j | observations) for every joint j: a master among the other joints, or independent.

    Hypothesis columns are the joints in world order followed by independence. Under D^j = i the
    observations of joint j are a sequential Dirichlet-multinomial whose counts are weighted by the
    probability w_i(x, y) that positions x, y of joint i lie in one segment (eq. 6); a border in bin q
    separates the bins <= q from the bins > q, so w_i(x, y) = prod over bins q from bin(x) up to but not
    including bin(y) of (1 - b_i[q]). Under independence every weight is one.

    Per hypothesis joint the weighted locked / unlocked counts are kept for every bin, so adding an
    observation costs O(N x bins) whatever the number of observations already held.
    """

    def __init__(self, world: World | Sequence[Joint], *,
                 segmentations: Mapping[str, Segmentation] | None = None,
                 use_changepoints: bool = True,
                 alpha: tuple[float, float] = DEFAULT_ALPHA,
                 revolute_bin_width: float = REVOLUTE_BIN_WIDTH,
                 prismatic_bin_width: float = PRISMATIC_BIN_WIDTH,
                 baseline_border_probability: float = BASELINE_BORDER_PROBABILITY,
                 independent_prior: float = INDEPENDENT_PRIOR) -> None:
        """Start from the prior; `segmentations` (joint -> border probabilities) are used only with
        `use_changepoints`, every other joint gets the constant `baseline_border_probability` per bin."""
        joints = tuple(world.joints if isinstance(world, World) else world)
        if not joints:
            raise BeliefError('joints: a belief needs at least one joint')
        names = tuple(joint.name for joint in joints)
        if len(set(names)) != len(names):
            raise BeliefError(f'joints: names must be unique, got {", ".join(names)}')
        if len(alpha) != 2 or not all(math.isfinite(a) and a > 0.0 for a in alpha):
            raise BeliefError(f'alpha: need two positive finite Dirichlet parameters, got {alpha!r}')
        for label, width in (('revolute_bin_width', revolute_bin_width),
                             ('prismatic_bin_width', prismatic_bin_width)):
            if not (math.isfinite(width) and width > 0.0):
                raise BeliefError(f'{label}: must be positive, got {width}')
        if not 0.0 <= baseline_border_probability < 1.0:
            raise BeliefError(f'baseline_border_probability: must lie in [0, 1), got {baseline_border_probability}')
        self._joints = joints
        self._names = names
        self._index = {name: index for index, name in enumerate(names)}
        self._alpha = np.array(alpha, dtype=np.float64)
        self._use_changepoints = bool(use_changepoints)
        self._prior = dependency_prior(np.array([joint.position for joint in joints]),
                                       independent=independent_prior)
        with np.errstate(divide='ignore'):
            self._log_prior = np.log(self._prior)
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
                self._segmentations[segmentation.joint] = segmentation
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
    def prior(self) -> NDArray[np.float64]:
        """Eq. 9 as an (N, N + 1) array, rows the joints, columns the masters then independence."""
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

    # --- updating ------------------------------------------------------------------------------
    def add(self, observation: Observation) -> None:
        """Condition on one observation in O(N x bins)."""
        joint = self.index(observation.joint)
        config = self.config_vector(observation.positions)
        self._accumulate(joint, config, observation.locked)
        self._observations.append(observation)
        self._configs.append(config)

    def extend(self, observations: Iterable[Observation]) -> None:
        """Add observations in order."""
        for observation in observations:
            self.add(observation)

    def set_segmentation(self, segmentation: Segmentation) -> None:
        """Use new border probabilities for one joint (a change-point update) and re-derive the posterior.

        Ignored when the belief was built with `use_changepoints=False` (the constant baseline stays).
        """
        self._check_segmentation(segmentation)
        if not self._use_changepoints:
            return
        self._segmentations[segmentation.joint] = segmentation
        self._rebuild()

    # --- reading -------------------------------------------------------------------------------
    def posterior_matrix(self) -> NDArray[np.float64]:
        """P(D^j = i | data) as an (N, N + 1) array laid out like `prior`."""
        log_post = self._log_prior + self._log_likelihood
        log_post -= log_post.max(axis=1, keepdims=True)
        post = np.exp(log_post)
        return post / post.sum(axis=1, keepdims=True)

    def posterior(self, joint: str) -> dict[str, float]:
        """Probability of each other joint being the master of `joint`, then of 'independent'."""
        row = self.index(joint)
        post = self.posterior_matrix()[row]
        result = {name: float(post[column]) for column, name in enumerate(self._names) if column != row}
        result[INDEPENDENT] = float(post[-1])
        return result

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
        """P(joint j locked at config k | D^j = h) as a (K, N, N + 1) array for configs of shape (K, N)."""
        points = self._check_configs(configs)
        bins = self._bins(points)
        rows = np.arange(len(self._names))
        locked = self._weights[1][rows[None, :, None], rows[None, None, :], bins[:, None, :]]
        unlocked = self._weights[0][rows[None, :, None], rows[None, None, :], bins[:, None, :]]
        count = points.shape[0]
        locked = np.concatenate([locked, np.broadcast_to(self._counts[None, :, 1:2], (count, rows.size, 1))], axis=2)
        unlocked = np.concatenate([unlocked, np.broadcast_to(self._counts[None, :, 0:1], (count, rows.size, 1))],
                                  axis=2)
        return (self._alpha[1] + locked) / (self._alpha.sum() + locked + unlocked)

    def predict_locked(self, joint: str, configs: NDArray[np.float64]) -> NDArray[np.float64]:
        """P(`joint` locked) at each configuration (rows of a (K, N) array), mixed over its posterior."""
        row = self.index(joint)
        per_hypothesis = self.hypothesis_locked(configs)[:, row, :]
        return per_hypothesis @ self.posterior_matrix()[row]

    # --- internals -----------------------------------------------------------------------------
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
        self._log_likelihood = np.zeros((count, count + 1))
        for observation, config in zip(self._observations, self._configs):
            self._accumulate(self._index[observation.joint], config, observation.locked)

    def _accumulate(self, joint: int, config: NDArray[np.float64], locked: bool) -> None:
        state = int(locked)
        rows = np.arange(len(self._names))
        bins = self._bins(config[None, :])[0]
        same = np.append(self._weights[state, joint, rows, bins], self._counts[joint, state])
        total = np.append(self._weights[:, joint, rows, bins].sum(axis=0), self._counts[joint].sum())
        self._log_likelihood[joint] += np.log((self._alpha[state] + same) / (self._alpha.sum() + total))
        here = self._cumulative[rows, bins][:, None]
        self._weights[state, joint] += np.exp(-np.abs(self._cumulative - here))
        self._counts[joint, state] += 1.0


def entropy_rows(probabilities: NDArray[np.float64]) -> NDArray[np.float64]:
    """Entropy [nat] of each row of a probability array (0 log 0 = 0)."""
    safe = np.where(probabilities > 0.0, probabilities, 1.0)
    return -(probabilities * np.log(safe)).sum(axis=-1)


def classification_correct(belief: Belief, truth: Mapping[str, str | None]) -> int:
    """How many joints have probability >= 0.5 on their true master (None: independence), Sec. IV-C."""
    correct = 0
    for joint in belief.names:
        if joint not in truth:
            raise BeliefError(f'truth: lacks the master of {joint!r}')
        master = truth[joint]
        key = INDEPENDENT if master is None else master
        posterior = belief.posterior(joint)
        if key not in posterior:
            raise BeliefError(f'truth: master {master!r} of {joint!r} is not another joint of the belief')
        correct += posterior[key] >= 0.5
    return correct
