"""Exact offline Bayesian change-point detection (Fearnhead 2006) for piecewise-constant Gaussian data.

Model: the signal is cut into segments; each segment is i.i.d. Gaussian with its own unknown mean
and precision under a conjugate normal-gamma prior (so a segment's evidence is a Student-t
marginal), and every one of the n - 1 gaps between samples is a segment border independently with
probability `hazard` (the constant-hazard, i.e. geometric, prior on segment lengths).

With this prior, P(border before sample t, y) = hazard * p(y[:t]) * p(y[t:] | border before t),
so one forward recursion over prefixes and one backward recursion over suffixes give every
per-sample posterior. Both are evaluated in blocks of samples: the contributions of earlier
segment starts to a whole block are a vectorised matrix of segment evidences (from cumulative
sums), and the coupling inside the block is a small unit-triangular linear system, rescaled so
that every entry lies in [0, 1] and solved by LAPACK. Segment starts whose filtering probability
falls below `truncation` are dropped (the standard pruning), and the backward pass runs over the
same surviving (start, end) pairs, so the probabilities stay those of one consistent model; the
cost is then near-linear in n. `truncation=0` keeps every start and is exact (O(n^2)).

scipy (LAPACK's triangular solve, log-gamma) is imported where the detector first runs, not with the
module: the nodes that import the explorer but never detect (maxce_node, oracle_node) start 0.5 s sooner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.errors import ChangePointError

_Value = TypeVar('_Value')

_MAD_TO_STD = 1.482602218505602  # 1 / Phi^-1(3/4): median absolute deviation -> standard deviation
_MEAN_ABS_TO_STD = math.sqrt(math.pi / 2.0)  # mean absolute value of N(0, s^2) is s * sqrt(2 / pi)


@dataclass(frozen=True)
class NormalGammaPrior:
    """Prior of one segment: precision ~ Gamma(alpha, rate=beta), mean | precision ~ N(mean, 1/(kappa*precision))."""

    mean: float
    kappa: float
    alpha: float
    beta: float

    def __post_init__(self) -> None:
        """Reject hyperparameters for which the segment evidence is undefined."""
        if not math.isfinite(self.mean):
            raise ChangePointError(f'normal-gamma prior: mean must be finite, got {self.mean}')
        for name in ('kappa', 'alpha', 'beta'):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ChangePointError(f'normal-gamma prior: {name} must be finite and > 0, got {value}')

    @classmethod
    def empirical(cls, signal: NDArray[np.float64], *, alpha: float = 1.0,
                  relative_noise_floor: float = 0.0) -> NormalGammaPrior:
        """Empirical-Bayes prior scaled to the signal, so that newtons, millinewtons or radians all work untuned.

        The noise scale s is the robust spread of the first differences (median absolute deviation
        divided by sqrt 2: jumps are rare among differences, so they do not inflate it). The prior
        expects precision 1/s^2 (beta = alpha * s^2) and centres segment means on the median with
        a prior standard deviation (sqrt(1/(kappa*precision))) equal to the largest deviation of
        the signal from its median, so every observed level is within one prior standard deviation.
        Multiplying the signal by a constant or adding one leaves the detected probabilities unchanged.
        `relative_noise_floor` keeps s at least that fraction of |median|: for averaged, nearly
        noise-free signals, where a slow drift of a few percent would otherwise count as a change.
        """
        if not (math.isfinite(relative_noise_floor) and relative_noise_floor >= 0.0):
            raise ChangePointError(f'relative_noise_floor must be finite and >= 0, got {relative_noise_floor}')
        values = _as_signal(signal)
        centre = float(np.median(values))
        diffs = np.abs(np.diff(values))
        noise = _MAD_TO_STD * float(np.median(diffs)) / math.sqrt(2.0)
        if noise == 0.0:  # quantised signals: more than half the differences are exactly zero
            noise = _MEAN_ABS_TO_STD * float(np.mean(diffs)) / math.sqrt(2.0)
        noise = max(noise, relative_noise_floor * abs(centre))
        if noise == 0.0:  # a constant signal: any positive scale gives the same (no-change) answer
            noise = 1e-9 * max(1.0, abs(centre))
        spread = max(float(np.max(np.abs(values - centre))), noise)
        return cls(mean=centre, kappa=(noise / spread) ** 2, alpha=alpha, beta=alpha * noise * noise)


class BayesianDetector:
    """Per-sample posterior change-point probabilities and the MAP segmentation of a 1-D signal.

    Settings (keyword-only):
      expected_length: prior mean segment length in samples; hazard = 1 / expected_length.
      prior: the segment prior; None means `NormalGammaPrior.empirical(signal)` at every `fit`.
      truncation: drop a candidate segment start once its filtering probability is below this
        (0 disables pruning: exact, O(n^2)); the dropped mass is at most about this per start.
      block: samples per vectorised block (a speed setting; results do not depend on it).

    After `fit(signal)`: `change_probability[t]` is P(a new segment starts at sample t | signal)
    (0 at t = 0), `log_evidence` is log p(signal), `prior_` the prior used; `predict()` returns
    the starts of the new segments of the MAP segmentation (ruptures returns segment ends
    including n; here the final n is left out).
    """

    def __init__(self, *, expected_length: float = 100.0, prior: NormalGammaPrior | None = None,
                 truncation: float = 1e-3, block: int = 64) -> None:
        if not (math.isfinite(expected_length) and expected_length > 1.0):
            raise ChangePointError(f'expected_length must be finite and > 1 sample, got {expected_length}')
        if not (math.isfinite(truncation) and 0.0 <= truncation < 1.0):
            raise ChangePointError(f'truncation must lie in [0, 1), got {truncation}')
        if block < 1:
            raise ChangePointError(f'block must be >= 1, got {block}')
        self.expected_length = float(expected_length)
        self.prior = prior
        self.truncation = float(truncation)
        self.block = int(block)
        self._probability: NDArray[np.float64] | None = None
        self._change_points: NDArray[np.intp] | None = None
        self._log_evidence = math.nan
        self._prior_used: NormalGammaPrior | None = None

    @property
    def hazard(self) -> float:
        """Prior probability of a border in each gap between samples."""
        return 1.0 / self.expected_length

    def fit(self, signal: NDArray[np.float64]) -> BayesianDetector:
        """Compute the posterior of `signal` (1-D, finite, at least 2 samples); returns self."""
        values = _as_signal(signal)
        prior = self.prior if self.prior is not None else NormalGammaPrior.empirical(values)
        log_h, log_q = math.log(self.hazard), math.log1p(-self.hazard)
        lattice = _Lattice(values, prior, log_h, log_q, self.truncation, self.block)
        n = values.shape[0]
        probability = np.zeros(n)
        probability[1:] = np.minimum(np.exp(lattice.log_posterior[1:n]), 1.0)
        self._probability = probability
        self._change_points = lattice.map_starts()
        self._log_evidence = float(lattice.log_prefix[n])
        self._prior_used = prior
        return self

    @property
    def change_probability(self) -> NDArray[np.float64]:
        """P(a new segment starts at sample t | signal) for every t; 0 at t = 0."""
        return self._fitted(self._probability)

    @property
    def log_evidence(self) -> float:
        """log p(signal) under the model, marginalised over all segmentations."""
        self._fitted(self._probability)
        return self._log_evidence

    @property
    def prior_(self) -> NormalGammaPrior:
        """The prior the last `fit` used (the empirical one when `prior` is None)."""
        return self._fitted(self._prior_used)

    def predict(self) -> NDArray[np.intp]:
        """Sample indices where a new segment starts in the MAP segmentation, ascending."""
        return self._fitted(self._change_points).copy()

    def _fitted(self, value: _Value | None) -> _Value:
        if value is None:
            raise ChangePointError('BayesianDetector: call fit(signal) first')
        return value


def _as_signal(signal: NDArray[np.float64]) -> NDArray[np.float64]:
    values = np.asarray(signal, dtype=np.float64)
    if values.ndim != 1:
        raise ChangePointError(f'signal must be 1-D, got shape {values.shape}')
    if values.shape[0] < 2:
        raise ChangePointError(f'signal needs at least 2 samples, got {values.shape[0]}')
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ChangePointError(
            f'signal has {bad.size} non-finite samples (first at index {bad[0]}: {values[bad[0]]})')
    return values


class _Lattice:
    """Forward-backward recursions over the segmentations that survive pruning.

    Forward: log_prefix[t] = log p(y[:t]) = log sum over the start s of the last segment of
    w(s) (1-h)^(t-1-s) L(s, t), with w(0) = 1, w(s) = h p(y[:s]) and L(s, t) the evidence of
    y[s:t]. Targets are processed in blocks; a block's `known` starts are the earlier starts
    still alive, its own samples are coupled by a triangular system. Pruning removes a start
    from all later blocks, so the surviving pairs (start, end) form a lattice, and the backward
    pass over B(t) = p(y[t:] | border before t) runs over exactly the same pairs: both passes
    then describe one well-defined model, and its probabilities are consistent.
    """

    def __init__(self, y: NDArray[np.float64], prior: NormalGammaPrior, log_h: float, log_q: float,
                 truncation: float, block: int) -> None:
        n = y.shape[0]
        self._n, self._block = n, min(block, n)
        self._blocks = -(-n // self._block)
        padded = self._blocks * self._block  # the last block is computed full length, then cut
        centred = np.concatenate((y - prior.mean, np.zeros(padded - n)))
        self._c1 = np.concatenate(([0.0], np.cumsum(centred)))
        self._c2 = 0.5 * np.concatenate(([0.0], np.cumsum(centred * centred)))
        length = np.arange(padded + 1, dtype=np.float64)
        # log L(s, t) = const[m] - shape[m] * log(beta + c2[t] - c2[s] - half_gain[m] * (c1[t] - c1[s])^2), m = t - s
        self._shape = prior.alpha + 0.5 * length
        from scipy.special import gammaln
        self._const = (gammaln(self._shape) - gammaln(prior.alpha) + prior.alpha * math.log(prior.beta)
                       + 0.5 * np.log(prior.kappa / (prior.kappa + length)) - 0.5 * math.log(2.0 * math.pi) * length)
        self._half_gain = 0.5 / (prior.kappa + length)
        self._beta = prior.beta
        self._log_h, self._log_q = log_h, log_q
        self._later, self._earlier = np.tril_indices(self._block, -1)
        self._inner = self._inner_terms()
        self._known_starts: list[NDArray[np.intp]] = []
        self.log_prefix = np.empty(padded + 1)
        self.log_prefix[0] = 0.0
        self._best = np.zeros(padded + 1)
        self._back = np.zeros(padded + 1, dtype=np.intp)
        self._forward(math.log(truncation) if truncation > 0.0 else -math.inf)
        self.log_posterior = self._backward()

    def _log_rate(self, start_c1: NDArray[np.float64], start_c2: NDArray[np.float64],
                  end_c1: NDArray[np.float64], end_c2: NDArray[np.float64],
                  length: NDArray[np.intp]) -> NDArray[np.float64]:
        """log L - const of segments from broadcastable cumulative sums at both ends (end_c2 includes beta)."""
        s1 = end_c1 - start_c1
        s1 *= s1
        s1 *= self._half_gain[length]
        rate = end_c2 - start_c2
        rate -= s1
        np.maximum(rate, self._beta, out=rate)
        np.log(rate, out=rate)
        rate *= self._shape[length]
        np.negative(rate, out=rate)
        return rate

    def _inner_terms(self) -> NDArray[np.float64]:
        """inner[b, k] = log h (1-h)^(t_j-1-t_i) L(t_i, t_j) for the k-th pair i < j of targets of block b."""
        distance = self._later - self._earlier
        fixed = self._log_h + (distance - 1) * self._log_q + self._const[distance]
        inner = np.empty((self._blocks, distance.shape[0]))
        chunk = max(1, 2 ** 20 // max(1, distance.shape[0]))
        for first in range(0, self._blocks, chunk):
            offset = (np.arange(first, min(first + chunk, self._blocks)) * self._block + 1)[:, None]
            earlier, later = offset + self._earlier[None, :], offset + self._later[None, :]
            inner[first:first + chunk] = self._log_rate(self._c1[earlier], self._c2[earlier], self._c1[later],
                                                        self._c2[later] + self._beta, later - earlier) + fixed
        return inner

    def _gap(self, starts: NDArray[np.intp], targets: NDArray[np.intp]) -> NDArray[np.float64]:
        """gap[k, j] = log (1-h)^(-1-s_k) L(s_k, t_j): a known start's term without w(s) and (1-h)^t_j."""
        length = targets[None, :] - starts[:, None]
        gap = self._log_rate(self._c1[starts][:, None], self._c2[starts][:, None], self._c1[targets][None, :],
                             (self._c2[targets] + self._beta)[None, :], length)
        gap += self._const[length]
        gap -= ((starts + 1) * self._log_q)[:, None]
        return gap

    def _forward(self, log_cut: float) -> None:
        log_h, log_q, size = self._log_h, self._log_q, self._block
        coupling = np.full((size, size), -np.inf)  # coupling[j, i]: log coefficient of p(y[:t_i]) in p(y[:t_j])
        starts = np.zeros(1, dtype=np.intp)  # known segment starts; the last is the block's first sample
        weight = np.zeros(1)                 # log w(s) of each known start
        best_weight = np.zeros(1)            # the same along the best (MAP) path
        for index in range(self._blocks):
            targets = np.arange(index * size + 1, (index + 1) * size + 1)
            self._known_starts.append(starts)
            coupling[self._later, self._earlier] = self._inner[index]
            gap = self._gap(starts, targets)
            column = targets * log_q
            known = gap + weight[:, None]
            log_p = _solve_block(_log_sum_exp(known, axis=0) + column, coupling)
            self.log_prefix[targets] = log_p
            best = self._best_path(targets, starts, gap + best_weight[:, None], column, coupling)
            # Prune: keep starts whose filtering probability at the block's end is >= truncation.
            last = targets[-1]
            keep_known = known[:, -1] >= log_cut + log_p[-1] - column[-1]
            keep_inner = coupling[-1, :-1] + log_p[:-1] >= log_cut + log_p[-1]
            starts = np.concatenate((starts[keep_known], targets[:-1][keep_inner], [last]))
            weight = np.concatenate((weight[keep_known], log_h + log_p[:-1][keep_inner], [log_h + log_p[-1]]))
            best_weight = np.concatenate((best_weight[keep_known], log_h + best[:-1][keep_inner],
                                          [log_h + best[-1]]))

    def _backward(self) -> NDArray[np.float64]:
        """log P(border before t | y) for t = 1..n-1 (index t), from B(t) = p(y[t:] | border before t).

        B runs over the forward's lattice, with B(n) = 1/h. Each block is solved for
        x(t) = h p(y[:t]) B(t) / p(y), the posterior itself: the forward guarantees every
        coefficient of that system is <= 1 and x <= 1, so no rescaling search is needed.
        """
        n, log_h, log_q, size = self._n, self._log_h, self._log_q, self._block
        coupling = np.full((size, size), -np.inf)  # coupling[i, j]: log coefficient of B(t_j) in B(t_i)
        incoming = np.full(n + 1, -np.inf)  # log of the contributions of later blocks to B
        incoming[n] = -log_h
        log_z = self.log_prefix[n]
        posterior = np.full(n + 1, -np.inf)
        for index in range(self._blocks - 1, -1, -1):
            targets = np.arange(index * size + 1, min(index * size + size, n) + 1)  # none beyond n
            starts = self._known_starts[index]
            coupling[self._earlier, self._later] = self._inner[index]
            count = targets.shape[0]
            scale = log_z - log_h - self.log_prefix[targets]  # log B(t) <= scale(t)
            transposed = coupling[:count, :count].T + scale[:, None]
            transposed -= scale[None, :]
            with np.errstate(under='ignore'):
                rhs = np.exp(incoming[targets] - scale)
            log_x = _solve_scaled(transposed, rhs, lower=False)
            posterior[targets] = log_x
            gap = self._gap(starts, targets)
            gap += (log_h + scale + log_x + targets * log_q)[None, :]
            incoming[starts] = np.logaddexp(incoming[starts], _log_sum_exp(gap, axis=1))
        return posterior

    def _best_path(self, targets: NDArray[np.intp], starts: NDArray[np.intp], known: NDArray[np.float64],
                   column: NDArray[np.float64], coupling: NDArray[np.float64]) -> NDArray[np.float64]:
        """Max-plus version of the forward block step: best log score and back pointer of every target."""
        rows = np.arange(targets.shape[0])
        arg = known.argmax(axis=0)
        best = known[arg, rows] + column
        back = starts[arg]
        scores = coupling + best[None, :]
        inner = scores.argmax(axis=1)
        candidate = scores[rows, inner]
        improved = np.flatnonzero(candidate > best)
        while improved.size:  # only where a border inside the block wins
            best[improved] = candidate[improved]
            back[improved] = targets[inner[improved]]
            scores = coupling[:, improved] + best[improved][None, :]
            inner = improved[scores.argmax(axis=1)]
            candidate = scores.max(axis=1)
            improved = np.flatnonzero(candidate > best)
        self._best[targets] = best
        self._back[targets] = back
        return best

    def map_starts(self) -> NDArray[np.intp]:
        """Starts (> 0) of the segments of the MAP segmentation, ascending."""
        found: list[int] = []
        t = self._n
        while t > 0:
            t = int(self._back[t])
            if t > 0:
                found.append(t)
        return np.array(found[::-1], dtype=np.intp)


def _log_sum_exp(values: NDArray[np.float64], *, axis: int) -> NDArray[np.float64]:
    top = values.max(axis=axis, keepdims=True)
    top[~np.isfinite(top)] = 0.0
    total = np.exp(values - top).sum(axis=axis)
    with np.errstate(divide='ignore'):  # every term -inf
        return np.log(total) + np.squeeze(top, axis=axis)


def _solve_block(base: NDArray[np.float64], coupling: NDArray[np.float64]) -> NDArray[np.float64]:
    """log x of x = exp(base) + exp(coupling) @ x for a strictly lower-triangular coupling, in log space.

    Rows are rescaled by the max-plus solution r (usually r = base: no border inside the block
    dominates), so every matrix entry exp(coupling[j, i] + r[i] - r[j]) and every right-hand side
    lies in [0, 1] and x / exp(r) in [1, 2^size]: no overflow, and substitution only adds
    non-negative terms.
    """
    transposed = coupling.T + base[:, None]
    transposed -= base[None, :]
    if transposed.max() <= 0.0:
        return base + _solve_scaled(transposed, np.ones_like(base), lower=True)
    scale = _max_plus(base, coupling)
    transposed = coupling.T + scale[:, None]
    transposed -= scale[None, :]
    return scale + _solve_scaled(transposed, np.exp(base - scale), lower=True)


def _solve_scaled(transposed: NDArray[np.float64], rhs: NDArray[np.float64], *, lower: bool) -> NDArray[np.float64]:
    """log x of (I - exp(transposed).T) x = rhs; `transposed` (overwritten) is in C order, i.e. Fortran for LAPACK."""
    from scipy.linalg.lapack import dtrtrs
    np.exp(transposed, out=transposed)
    np.negative(transposed, out=transposed)
    ratio, _ = dtrtrs(transposed.T, rhs, lower=int(lower), unitdiag=1)
    with np.errstate(divide='ignore'):  # a probability below 1e-308 is 0
        return np.log(ratio)


def _max_plus(base: NDArray[np.float64], coupling: NDArray[np.float64]) -> NDArray[np.float64]:
    """Solution r of r[j] = max(base[j], max_i coupling[j, i] + r[i]) for a strictly triangular coupling.

    Fixed-point iteration from r = base; a sweep only needs the columns that changed in the last one.
    """
    scale = base.copy()
    changed = np.arange(base.shape[0])
    while changed.size:
        candidate = (coupling[:, changed] + scale[changed][None, :]).max(axis=1)
        changed = np.flatnonzero(candidate > scale)
        scale[changed] = candidate[changed]
    return scale
