"""The dependency prior and the Belief, checked against a plain-loop evaluation of eq. 5, 6 and 9."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jointdep_core.belief import DEFAULT_ALPHA, DEFAULT_INDEPENDENT_ALPHA, Belief, BeliefError, classification_correct
from jointdep_core.observations import Observation
from jointdep_core.prior import PriorError, dependency_prior
from jointdep_core.segments import Segmentation
from jointdep_core.world import load_world
from model_brute_force import (
    ALPHA, WIDTH, brute_likelihood, brute_posterior, brute_prior, master_sets, random_case, random_observations,
    random_segmentations, small_joints,
)


def key_borders(elsewhere: float, border: float) -> Segmentation:
    """pr2_cabinet key in 1 degree bins with borders in bins 72 and 92 (edges at 73 and 93 degrees)."""
    probabilities = np.full(Segmentation.constant('key', 0.0, 3.1416, math.radians(1.0), 0.0).bins, elsewhere)
    probabilities[[72, 92]] = border
    return Segmentation('key', 0.0, 3.1416, math.radians(1.0), probabilities)


# --- tests ------------------------------------------------------------------------------------------

def test_prior_sums_to_one_with_zero_self_dependency_and_independence_at_point_seven() -> None:
    rng = np.random.default_rng(1)
    prior = dependency_prior(rng.uniform(-1.0, 1.0, (5, 3)))
    np.testing.assert_allclose(prior.sum(axis=1), 1.0, atol=1e-12)
    assert np.all(np.diag(prior[:, :5]) == 0.0)
    np.testing.assert_allclose(prior[:, 5], 0.7)


def test_prior_is_proportional_to_inverse_distance() -> None:
    joints = small_joints()
    np.testing.assert_allclose(dependency_prior(np.array([j.position for j in joints])), brute_prior(joints),
                               atol=1e-12)


def test_prior_of_a_lone_joint_is_independence() -> None:
    np.testing.assert_array_equal(dependency_prior(np.zeros((1, 3))), [[0.0, 1.0]])


@pytest.mark.parametrize(('positions', 'independent', 'message'), [
    (np.zeros((2, 2)), 0.7, r'expected an \(N, 3\) array with N >= 1, got shape \(2, 2\)'),
    (np.array([[0.0, 0.0, np.nan], [1.0, 0.0, 0.0]]), 0.7, 'must be finite'),
    (np.zeros((2, 3)), 0.7, 'two joints share a position'),
    (np.eye(3), 1.0, r'independent prior: must lie in \(0, 1\), got 1.0'),
])
def test_prior_rejects_bad_input(positions: np.ndarray, independent: float, message: str) -> None:
    with pytest.raises(PriorError, match=message):
        dependency_prior(positions, independent=independent)


@pytest.mark.parametrize('max_masters', [1, 2])
def test_fresh_belief_is_the_prior(max_masters: int) -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world, max_masters=max_masters)
    posteriors = belief.posteriors()
    assert list(posteriors) == ['drawer', 'key']
    assert posteriors['drawer'] == pytest.approx({'key': 0.3, 'independent': 0.7}, abs=1e-12)
    assert posteriors['key'] == pytest.approx({'drawer': 0.3, 'independent': 0.7}, abs=1e-12)
    expected = -(0.3 * math.log(0.3) + 0.7 * math.log(0.7))
    assert belief.entropy('drawer') == pytest.approx(expected, abs=1e-12)
    assert belief.entropy_sum() == pytest.approx(2 * expected, abs=1e-12)


@pytest.mark.parametrize(('seed', 'max_masters', 'count'), [(seed, 1, 3) for seed in range(6)]
                         + [(seed, 2, 4) for seed in range(6)])
def test_posterior_equals_brute_force(seed: int, max_masters: int, count: int) -> None:
    rng = np.random.default_rng(seed)
    joints = small_joints(count)
    segmentations = random_segmentations(rng, count)
    observations = random_observations(rng, 14, joints=count)
    belief = Belief(joints, segmentations=segmentations, alpha=ALPHA, max_masters=max_masters)
    belief.extend(observations)
    borders = {name: list(s.border_probability) for name, s in segmentations.items()}
    np.testing.assert_allclose(belief.posterior_matrix(),
                               brute_posterior(joints, observations, borders, max_masters), rtol=0.0, atol=1e-9)


@pytest.mark.parametrize('max_masters', [1, 2])
def test_baseline_without_changepoints_is_a_constant_border_probability(max_masters: int) -> None:
    rng = np.random.default_rng(7)
    joints = small_joints(4)
    observations = random_observations(rng, 10, joints=4)
    belief = Belief(joints, segmentations=random_segmentations(rng, 4), use_changepoints=False,
                    revolute_bin_width=WIDTH, baseline_border_probability=0.2, max_masters=max_masters)
    belief.extend(observations)
    borders = {f'j{n}': [0.2] * 10 for n in range(4)}
    np.testing.assert_allclose(belief.posterior_matrix(),
                               brute_posterior(joints, observations, borders, max_masters), rtol=0.0, atol=1e-9)


def test_set_segmentation_recomputes_as_if_known_from_the_start() -> None:
    rng = np.random.default_rng(3)
    joints = small_joints()
    first, second = random_segmentations(rng), random_segmentations(rng)
    observations = random_observations(rng, 10)
    updated = Belief(joints, segmentations=first)
    updated.extend(observations)
    updated.set_segmentation(second['j1'])
    fresh = Belief(joints, segmentations={**first, 'j1': second['j1']})
    fresh.extend(observations)
    np.testing.assert_allclose(updated.posterior_matrix(), fresh.posterior_matrix(), atol=1e-12)
    assert updated.segmentation('j1') is second['j1']


def test_set_segmentation_is_ignored_by_the_baseline_belief() -> None:
    joints = small_joints()
    belief = Belief(joints, use_changepoints=False, revolute_bin_width=WIDTH)
    belief.set_segmentation(Segmentation('j0', 0.0, 1.0, WIDTH, np.full(10, 0.9)))
    np.testing.assert_allclose(belief.segmentation('j0').border_probability, 0.05)


def test_observations_all_in_one_master_segment_leave_the_posterior_at_the_prior() -> None:
    """With the same Dirichlet parameters under independence as in a segment, one segment explains nothing more."""
    world = load_world('pr2_cabinet')
    belief = Belief(world, segmentations={'key': key_borders(0.0, 0.95)}, independent_alpha=DEFAULT_ALPHA)
    for step, (angle, locked) in enumerate([(0.1, True), (0.5, True), (1.2, False), (0.9, True)]):
        belief.add(Observation(step, 'drawer', locked, {'key': angle, 'drawer': 0.0}, 'test'))
    assert belief.posterior('drawer') == pytest.approx({'key': 0.3, 'independent': 0.7}, abs=1e-12)


def test_a_joint_seen_locked_is_all_but_ruled_out_as_independent() -> None:
    """Independent joints are free (DEFAULT_INDEPENDENT_ALPHA): one locked answer moves the mass to the masters,
    free answers keep it on independence."""
    world = load_world('pr2_cabinet')
    belief = Belief(world, segmentations={'key': key_borders(0.0, 0.95)})
    belief.add(Observation(0, 'drawer', True, {'key': 0.1, 'drawer': 0.0}, 'test'))
    belief.add(Observation(1, 'key', False, {'key': 0.1, 'drawer': 0.0}, 'test'))
    alpha_free, alpha_locked = DEFAULT_INDEPENDENT_ALPHA
    independent = 0.7 * alpha_locked / (alpha_free + alpha_locked)
    assert belief.posterior('drawer')['independent'] == pytest.approx(independent / (independent + 0.3 * 0.5))
    assert belief.posterior('drawer')['independent'] < 0.01
    assert belief.posterior('key')['independent'] > 0.7


def test_contradicting_observations_in_two_master_segments_move_mass_to_the_master() -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world, segmentations={'key': key_borders(1e-3, 0.9)})
    belief.add(Observation(0, 'drawer', True, {'key': 0.2, 'drawer': 0.0}, 'test'))
    belief.add(Observation(1, 'drawer', False, {'key': 1.4, 'drawer': 0.0}, 'test'))
    first = belief.posterior('drawer')['key']
    assert first > 0.6
    belief.add(Observation(2, 'drawer', True, {'key': 2.5, 'drawer': 0.0}, 'test'))
    belief.add(Observation(3, 'drawer', False, {'key': 1.45, 'drawer': 0.1}, 'test'))
    assert belief.posterior('drawer')['key'] > 0.8
    assert belief.posterior('key') == pytest.approx({'drawer': 0.3, 'independent': 0.7}, abs=1e-12)


@pytest.mark.parametrize('max_masters', [1, 2])
def test_predictive_mixes_the_hypotheses_with_the_posterior(max_masters: int) -> None:
    rng = np.random.default_rng(11)
    case = random_case(rng, 12, max_masters=max_masters, joints=4)
    joints, observations, borders, belief = case.joints, case.observations, case.borders, case.belief
    configs = rng.uniform(0.0, 1.0, (5, 4))
    predicted = belief.predict_locked('j2', configs)
    prior = brute_prior(joints, max_masters)[2]
    hypotheses = [tuple(f'j{i}' for i in members) for members in master_sets(4, max_masters)]
    for row, config in enumerate(configs):
        probe = Observation(99, 'j2', True, {f'j{n}': float(config[n]) for n in range(4)})
        before = sum(p * brute_likelihood('j2', h, observations, borders) for p, h in zip(prior, hypotheses))
        after = sum(p * brute_likelihood('j2', h, [*observations, probe], borders) for p, h in zip(prior, hypotheses))
        assert predicted[row] == pytest.approx(after / before, abs=1e-9)


def test_classification_counts_joints_with_the_true_master_at_half_or_more() -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world)
    assert classification_correct(belief, world.truth()) == 1
    assert classification_correct(belief, {'drawer': None, 'key': None}) == 2


def test_belief_keeps_the_observations_and_ignores_extra_positions() -> None:
    belief = Belief(load_world('pr2_cabinet'))
    observation = Observation(0, 'drawer', True, {'key': 0.0, 'drawer': 0.0, 'r_wrist_roll_joint': 1.0})
    belief.add(observation)
    assert belief.observations == (observation,)


@pytest.mark.parametrize(('call', 'message'), [
    (lambda b: b.posterior('door'), r"unknown joint 'door'; known joints: drawer, key"),
    (lambda b: b.add(Observation(0, 'door', True, {'key': 0.0, 'drawer': 0.0})), r"unknown joint 'door'"),
    (lambda b: b.add(Observation(0, 'drawer', True, {'drawer': 0.0})), 'configuration: lacks the position of key'),
    (lambda b: b.predict_locked('drawer', np.zeros((4, 3))), r'expected shape \(K, 2\), got \(4, 3\)'),
    (lambda b: b.predict_locked('drawer', np.full((1, 2), np.inf)), 'configurations: positions must be finite'),
    (lambda b: b.set_segmentation(Segmentation.constant('door', 0.0, 1.0, 0.1, 0.1)),
     "segmentation of unknown joint 'door'"),
    (lambda b: classification_correct(b, {'drawer': 'key'}), "truth: lacks the master of 'key'"),
    (lambda b: classification_correct(b, {'drawer': 'drawer', 'key': None}),
     "truth: master 'drawer' of 'drawer' is not another joint"),
])
def test_belief_queries_with_unknown_things_raise(call: object, message: str) -> None:
    belief = Belief(load_world('pr2_cabinet'))
    with pytest.raises(BeliefError, match=message):
        call(belief)  # type: ignore[operator]


@pytest.mark.parametrize(('settings', 'message'), [
    ({'alpha': (0.1, 0.0)}, r'alpha: need two positive finite Dirichlet parameters, got \(0.1, 0.0\)'),
    ({'revolute_bin_width': 0.0}, 'revolute_bin_width: must be positive, got 0.0'),
    ({'prismatic_bin_width': float('nan')}, 'prismatic_bin_width: must be positive, got nan'),
    ({'baseline_border_probability': 1.0}, r'baseline_border_probability: must lie in \[0, 1\), got 1.0'),
])
def test_belief_rejects_bad_settings(settings: dict[str, object], message: str) -> None:
    with pytest.raises(BeliefError, match=message):
        Belief(load_world('pr2_cabinet'), **settings)  # type: ignore[arg-type]


def test_belief_rejects_no_or_duplicate_joints() -> None:
    with pytest.raises(BeliefError, match='a belief needs at least one joint'):
        Belief(())
    joint = small_joints()[0]
    with pytest.raises(BeliefError, match='names must be unique, got j0, j0'):
        Belief((joint, joint))
