"""The Bayesian change-point detector against brute force and known change points."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.special import gammaln

from jointdep_core.changepoint import BayesianDetector, ChangePointError, NormalGammaPrior, piecewise_constant


def _segment_log_evidence(y: NDArray[np.float64], prior: NormalGammaPrior) -> float:
    """Normal-gamma marginal likelihood of one segment, written out from the textbook formula."""
    m = len(y)
    kappa = prior.kappa + m
    alpha = prior.alpha + m / 2
    mean = float(np.mean(y))
    beta = (prior.beta + 0.5 * float(np.sum((y - mean) ** 2))
            + prior.kappa * m * (mean - prior.mean) ** 2 / (2 * kappa))
    return (gammaln(alpha) - gammaln(prior.alpha) + prior.alpha * math.log(prior.beta) - alpha * math.log(beta)
            + 0.5 * math.log(prior.kappa / kappa) - 0.5 * m * math.log(2 * math.pi))


def _brute_force(y: NDArray[np.float64], prior: NormalGammaPrior,
                 hazard: float) -> tuple[NDArray[np.float64], float, list[int]]:
    """P(change at t), log evidence and MAP change points by enumerating all 2^(n-1) segmentations."""
    n = len(y)
    log_joint = []
    borders = []
    for mask in itertools.product([False, True], repeat=n - 1):
        starts = [t + 1 for t in range(n - 1) if mask[t]]
        edges = [0, *starts, n]
        value = len(starts) * math.log(hazard) + (n - 1 - len(starts)) * math.log(1 - hazard)
        for a, b in zip(edges, edges[1:], strict=False):
            value += _segment_log_evidence(y[a:b], prior)
        log_joint.append(value)
        borders.append(starts)
    log_z = float(np.logaddexp.reduce(log_joint))
    probability = np.zeros(n)
    for value, starts in zip(log_joint, borders, strict=True):
        for t in starts:
            probability[t] += math.exp(value - log_z)
    return probability, log_z, borders[int(np.argmax(log_joint))]


@pytest.mark.parametrize('n', [2, 3, 5, 8, 12])
@pytest.mark.parametrize('block', [1, 3, 64])
def test_exact_probabilities_equal_brute_force_enumeration(n: int, block: int) -> None:
    rng = np.random.default_rng(100 + n)
    y = rng.normal(size=n)
    y[n // 2:] += 2.5
    prior = NormalGammaPrior(mean=0.3, kappa=0.4, alpha=1.5, beta=0.7)
    expected, log_z, best = _brute_force(y, prior, hazard=0.2)
    detector = BayesianDetector(expected_length=5.0, prior=prior, truncation=0.0, block=block).fit(y)
    np.testing.assert_allclose(detector.change_probability, expected, rtol=0, atol=1e-9)
    assert detector.log_evidence == pytest.approx(log_z, abs=1e-9)
    assert detector.predict().tolist() == best


def test_exact_probabilities_with_empirical_prior_equal_brute_force() -> None:
    rng = np.random.default_rng(7)
    y = np.concatenate((rng.normal(0.0, 2.0, 5), rng.normal(9.0, 2.0, 6)))
    detector = BayesianDetector(expected_length=20.0, truncation=0.0).fit(y)
    expected, _, _ = _brute_force(y, detector.prior_, hazard=0.05)
    np.testing.assert_allclose(detector.change_probability, expected, rtol=0, atol=1e-9)


def test_precision_and_recall_are_one_over_200_seeded_signals() -> None:
    misses = false_alarms = 0
    for seed in range(200):
        rng = np.random.default_rng(seed)
        noise = (0.01, 1.0, 50.0)[seed % 3]
        truth = piecewise_constant(rng, samples=int(rng.integers(150, 400)), changes=int(rng.integers(1, 5)),
                                   noise_std=noise, min_length=30, min_jump=3.0, max_jump=6.0,
                                   offset=float(rng.normal()) * 10 * noise)
        detector = BayesianDetector().fit(truth.signal)
        found = detector.predict()
        true = truth.change_points
        misses += sum(found.size == 0 or int(np.min(np.abs(found - c))) > 2 for c in true)
        high = np.flatnonzero(detector.change_probability > 0.5)
        wrong = np.concatenate((found, high))
        false_alarms += sum(int(np.min(np.abs(true - p))) > 2 for p in wrong)
    assert (misses, false_alarms) == (0, 0)


def test_jump_smaller_than_noise_gives_no_confident_change_point() -> None:
    truth = piecewise_constant(np.random.default_rng(3), samples=300, changes=0)
    detector = BayesianDetector().fit(truth.signal)
    assert detector.predict().size == 0
    assert detector.change_probability.max() < 0.5


def test_result_does_not_depend_on_the_scale_or_offset_of_the_signal() -> None:
    truth = piecewise_constant(np.random.default_rng(11), samples=400, changes=3)
    reference = BayesianDetector().fit(truth.signal)
    scaled = BayesianDetector().fit(1e-3 * truth.signal + 42.0)
    np.testing.assert_allclose(scaled.change_probability, reference.change_probability, atol=1e-6)
    assert scaled.predict().tolist() == reference.predict().tolist()


def test_pruned_probabilities_stay_close_to_exact_ones() -> None:
    truth = piecewise_constant(np.random.default_rng(5), samples=1500, changes=4, min_jump=1.0, max_jump=4.0)
    exact = BayesianDetector(truncation=0.0).fit(truth.signal)
    for truncation, tolerance in ((1e-3, 3e-2), (1e-5, 1e-3)):
        pruned = BayesianDetector(truncation=truncation).fit(truth.signal)
        np.testing.assert_allclose(pruned.change_probability, exact.change_probability, atol=tolerance)
        assert pruned.predict().tolist() == exact.predict().tolist()


def test_result_does_not_depend_on_block_size() -> None:
    truth = piecewise_constant(np.random.default_rng(9), samples=500, changes=3)
    reference = BayesianDetector(block=64).fit(truth.signal)
    for block in (1, 7, 200, 1000):
        other = BayesianDetector(block=block, truncation=0.0).fit(truth.signal)
        exact = BayesianDetector(block=64, truncation=0.0).fit(truth.signal)
        np.testing.assert_allclose(other.change_probability, exact.change_probability, atol=1e-9)
    assert reference.predict().tolist() == truth.change_points.tolist()


def test_constant_signal_has_no_change_point() -> None:
    detector = BayesianDetector().fit(np.full(50, 3.0))
    assert detector.predict().size == 0
    assert np.all(np.isfinite(detector.change_probability))
    assert detector.change_probability.max() < 0.5


@pytest.mark.parametrize(('signal', 'match'), [
    (np.zeros((3, 2)), 'must be 1-D'),
    (np.zeros(1), 'at least 2 samples'),
    (np.array([1.0, np.nan, 2.0]), r'1 non-finite samples \(first at index 1'),
])
def test_bad_signals_are_rejected(signal: NDArray[np.float64], match: str) -> None:
    with pytest.raises(ChangePointError, match=match):
        BayesianDetector().fit(signal)


@pytest.mark.parametrize(('settings', 'match'), [
    ({'expected_length': 1.0}, 'expected_length must be finite and > 1'),
    ({'truncation': 1.0}, r'truncation must lie in \[0, 1\)'),
    ({'block': 0}, 'block must be >= 1'),
])
def test_bad_settings_are_rejected(settings: dict[str, float], match: str) -> None:
    with pytest.raises(ChangePointError, match=match):
        BayesianDetector(**settings)  # type: ignore[arg-type]


@pytest.mark.parametrize(('field', 'value', 'match'), [
    ('mean', math.inf, 'mean must be finite'),
    ('kappa', 0.0, 'kappa must be finite and > 0'),
    ('alpha', -1.0, 'alpha must be finite and > 0'),
    ('beta', math.nan, 'beta must be finite and > 0'),
])
def test_bad_prior_is_rejected(field: str, value: float, match: str) -> None:
    values = {'mean': 0.0, 'kappa': 1.0, 'alpha': 1.0, 'beta': 1.0, field: value}
    with pytest.raises(ChangePointError, match=match):
        NormalGammaPrior(**values)


def test_results_before_fit_raise() -> None:
    detector = BayesianDetector()
    with pytest.raises(ChangePointError, match='call fit'):
        detector.predict()
    with pytest.raises(ChangePointError, match='call fit'):
        _ = detector.change_probability


def test_generator_places_change_points_with_minimum_segment_length() -> None:
    truth = piecewise_constant(np.random.default_rng(1), samples=200, changes=5, min_length=30)
    edges = np.concatenate(([0], truth.change_points, [200]))
    assert np.all(np.diff(edges) >= 30)
    jumps = np.abs(np.diff(truth.levels))
    assert np.all((jumps >= 3.0) & (jumps <= 6.0))
    with pytest.raises(ChangePointError, match='cannot place 7 change points'):
        piecewise_constant(np.random.default_rng(1), samples=200, changes=7, min_length=30)
    with pytest.raises(ChangePointError, match='need noise_std > 0'):
        piecewise_constant(np.random.default_rng(1), samples=200, changes=1, noise_std=0.0)
