"""MaxCE / expected-entropy / random action choice, the candidate set and failed motions."""

from __future__ import annotations

import numpy as np
import pytest

from jointdep_core.belief import DEFAULT_INDEPENDENT_ALPHA, Belief, BeliefError
from jointdep_core.candidates import candidate_configurations
from jointdep_core.observations import FAILED_MOTION, Observation, failed_motion_observation
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import expect_motion_failures, Action, StrategyError, choose_action, score_candidates
from jointdep_core.world import load_world
from model_brute_force import brute_scores, random_case, random_observations, random_segmentations, small_joints


def one_joint_layout(rng: np.random.Generator, joints: int) -> np.ndarray:
    """The candidate layout: row 0 stays, every other row moves one joint (each joint twice, into one bin)."""
    configs = np.tile(rng.uniform(0.0, 1.0, joints), (2 * joints + 1, 1))
    targets = rng.uniform(0.0, 0.98, joints)
    configs[np.arange(1, 2 * joints + 1), np.repeat(np.arange(joints), 2)] = np.stack(
        [targets, targets + 0.01], axis=1).ravel()
    return configs


@pytest.mark.parametrize(('seed', 'one_joint_moves'), [(0, False), (1, False), (2, False), (3, True), (4, True)])
def test_scores_equal_brute_force_augmented_posteriors(seed: int, one_joint_moves: bool) -> None:
    rng = np.random.default_rng(100 + seed)
    case = random_case(rng, 7)
    joints, observations, borders, belief = case.joints, case.observations, case.borders, case.belief
    if one_joint_moves:
        configs = one_joint_layout(rng, 3)
    else:
        configs = rng.uniform(0.0, 1.0, (4, 3))
    scores = {objective: score_candidates(belief, configs, objective=objective)
              for objective in ('kl', 'cross_entropy', 'expected_entropy')}
    for row, config in enumerate(configs):
        for joint in range(3):
            expected = brute_scores(joints, observations, borders,
                                    {f'j{n}': float(config[n]) for n in range(3)}, joint)
            for objective, value in expected.items():
                assert scores[objective][row, joint] == pytest.approx(value, abs=1e-9), (objective, row, joint)


@pytest.mark.parametrize(('seed', 'one_joint_moves'), [(0, True), (1, True), (2, False)])
def test_scores_over_master_pairs_equal_brute_force(seed: int, one_joint_moves: bool) -> None:
    rng = np.random.default_rng(200 + seed)
    case = random_case(rng, 12, max_masters=2, joints=4)
    joints, observations, borders, belief = case.joints, case.observations, case.borders, case.belief
    if one_joint_moves:
        configs = one_joint_layout(rng, 4)
    else:
        configs = rng.uniform(0.0, 1.0, (3, 4))
    for objective in ('kl', 'cross_entropy', 'expected_entropy'):
        scores = score_candidates(belief, configs, objective=objective)
        for row, config in enumerate(configs):
            for joint in range(4):
                expected = brute_scores(joints, observations, borders, {f'j{n}': float(config[n]) for n in range(4)},
                                        joint, max_masters=2)[objective]
                assert scores[row, joint] == pytest.approx(expected, abs=1e-9), (objective, row, joint)


def test_scores_with_unreliable_answers_treat_the_coming_answer_as_flipped_with_p_wrong() -> None:
    rng = np.random.default_rng(9)
    belief = random_case(rng, 10, max_masters=2, joints=4).belief
    configs = np.tile(rng.uniform(0.0, 1.0, 4), (4, 1))
    configs[1:, 2] = [0.1, 0.5, 0.9]
    scores = score_candidates(belief, configs, objective='kl', p_wrong=0.2)
    posterior = belief.posterior_matrix()
    locked = 0.8 * belief.hypothesis_locked(configs) + 0.2 * (1.0 - belief.hypothesis_locked(configs))
    for row in range(4):
        for joint in range(4):
            expected = 0.0
            for answer in (locked[row, joint], 1.0 - locked[row, joint]):
                outcome = float(answer @ posterior[joint])
                after = posterior[joint] * answer / outcome
                mask = posterior[joint] > 0.0
                expected += outcome * float(np.sum(posterior[joint][mask] * np.log(posterior[joint][mask]
                                                                                     / after[mask])))
            assert scores[row, joint] == pytest.approx(expected, abs=1e-12)


def test_cross_entropy_is_kl_plus_the_current_entropy() -> None:
    rng = np.random.default_rng(5)
    belief = Belief(small_joints(), segmentations=random_segmentations(rng))
    belief.extend(random_observations(rng, 6))
    configs = rng.uniform(0.0, 1.0, (10, 3))
    difference = (score_candidates(belief, configs, objective='cross_entropy')
                  - score_candidates(belief, configs, objective='kl'))
    np.testing.assert_allclose(difference, np.broadcast_to(belief.entropies(), (10, 3)), atol=1e-12)


def test_candidates_start_at_the_current_configuration_and_move_one_joint_within_limits() -> None:
    world = load_world('cupboard_with_lock')
    belief = Belief(world)
    current = np.array([0.2, 1.0])
    configs = candidate_configurations(belief, current, count=2000, rng=np.random.default_rng(0))
    assert configs.shape == (2000, 2)
    np.testing.assert_array_equal(configs[0], current)
    assert np.all((configs != current).sum(axis=1)[1:] <= 1)
    assert np.all(configs >= world.lower) and np.all(configs <= world.upper)
    key = configs[configs[:, 0] == 0.2, 1]
    assert np.mean(key == 0.0) + np.mean(key == world.upper[1]) > 0.05        # exactly at the limits
    np.testing.assert_array_equal(configs, candidate_configurations(belief, current, count=2000,
                                                                    rng=np.random.default_rng(0)))


def test_no_candidate_moves_a_joint_by_half_a_bin_or_less() -> None:
    # a joint a hair below its upper limit: a target at the limit would "reach" without the joint being free
    world = load_world('cupboard_with_lock')
    belief = Belief(world)
    width = np.array([belief.segmentation(name).bin_width for name in belief.names])
    current = world.upper - 1e-7
    configs = candidate_configurations(belief, current, count=4000, rng=np.random.default_rng(3))
    step = np.abs(configs - current)
    assert np.all((step == 0.0) | (step > 0.5 * width))
    assert np.any(step > 0.5 * width)


def test_candidates_crowd_around_high_border_probability() -> None:
    world = load_world('pr2_cabinet')
    bins = Segmentation.constant('key', 0.0, 3.1416, np.radians(1.0), 0.0).bins
    border = np.full(bins, 1e-4)
    border[100] = 0.9
    belief = Belief(world, segmentations={'key': Segmentation('key', 0.0, 3.1416, np.radians(1.0), border)})
    configs = candidate_configurations(belief, np.zeros(2), count=4000, rng=np.random.default_rng(1))
    key = configs[configs[:, 1] != 0.0, 1]
    near = np.abs(key - np.radians(101.0)) < np.radians(3.0)
    assert near.mean() > 0.2            # a 6 degree window out of 180 would hold ~3 % uniformly


def test_maxce_picks_the_best_scored_pair() -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world)
    belief.add(Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 0.0}, 'sim'))
    action = choose_action(belief, {'drawer': 0.0, 'key': 0.0}, strategy='maxce', rng=np.random.default_rng(2),
                           candidates=500)
    configs = candidate_configurations(belief, np.zeros(2), count=500, rng=np.random.default_rng(2))
    scores = expect_motion_failures(belief, configs, score_candidates(belief, configs, objective='kl'))
    row = int(np.flatnonzero((configs == [action.target[name] for name in belief.names]).all(axis=1))[0])
    assert isinstance(action, Action) and action.score == pytest.approx(scores.max(), abs=1e-15)
    assert scores[row, belief.index(action.query_joint)] == pytest.approx(scores.max(), abs=1e-15)
    assert action.moved == tuple(name for name, value in zip(belief.names, configs[row]) if value != 0.0)


def test_entropy_strategy_minimises_the_expected_entropy() -> None:
    rng = np.random.default_rng(8)
    belief = Belief(small_joints(), segmentations=random_segmentations(rng))
    belief.extend(random_observations(rng, 6))
    current = {'j0': 0.5, 'j1': 0.5, 'j2': 0.5}
    action = choose_action(belief, current, strategy='entropy', rng=np.random.default_rng(3), candidates=300)
    configs = candidate_configurations(belief, np.full(3, 0.5), count=300, rng=np.random.default_rng(3))
    expected = expect_motion_failures(belief, configs, score_candidates(belief, configs, objective='expected_entropy'))
    assert action.score == pytest.approx(expected.min(), abs=1e-15)


def test_a_move_of_a_joint_believed_locked_is_worth_about_staying() -> None:
    world = load_world('pr2_cabinet')
    belief = Belief(world)
    here = {'drawer': 0.0, 'key': 0.0}
    belief.extend([Observation(i, 'drawer', True, here, 'sim') for i in range(5)])
    configs = np.array([[0.0, 0.0], [0.3, 0.0], [0.0, 1.5]])       # stay, move the drawer, move the key
    raw = score_candidates(belief, configs, objective='kl')
    mixed = expect_motion_failures(belief, configs, raw)
    p_drawer = float(belief.predict_locked('drawer', configs[:1])[0])
    p_key = float(belief.predict_locked('key', configs[:1])[0])
    alpha_free, alpha_locked = DEFAULT_INDEPENDENT_ALPHA
    assert p_drawer > 0.9 and p_key == pytest.approx(0.7 * alpha_locked / (alpha_free + alpha_locked) + 0.3 * 0.5)
    np.testing.assert_allclose(mixed[0], raw[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(mixed[1], (1 - p_drawer) * raw[1] + p_drawer * raw[0], rtol=1e-12)
    np.testing.assert_allclose(mixed[2], (1 - p_key) * raw[2] + p_key * raw[0], rtol=1e-12)


def test_random_strategy_is_seeded_and_covers_every_joint() -> None:
    belief = Belief(small_joints())
    current = {'j0': 0.0, 'j1': 0.0, 'j2': 0.0}
    first = [choose_action(belief, current, strategy='random', rng=np.random.default_rng(4), candidates=50)
             for _ in range(2)]
    assert first[0] == first[1]
    rng = np.random.default_rng(5)
    queried = {choose_action(belief, current, strategy='random', rng=rng, candidates=50).query_joint
               for _ in range(40)}
    assert queried == {'j0', 'j1', 'j2'}


def test_ties_at_the_start_are_broken_by_the_generator() -> None:
    belief = Belief(load_world('pr2_cabinet'))
    current = {'drawer': 0.0, 'key': 0.0}
    targets = {tuple(choose_action(belief, current, strategy='maxce', rng=np.random.default_rng(seed),
                                   candidates=100).target.values()) for seed in range(5)}
    assert len(targets) > 1


def test_failed_motion_is_the_moved_joint_locked_where_it_started() -> None:
    start = {'drawer': 0.0, 'key': 0.4}
    observation = failed_motion_observation(7, 'drawer', start)
    assert observation == Observation(7, 'drawer', True, start, FAILED_MOTION)
    belief = Belief(load_world('pr2_cabinet'))
    belief.add(observation)
    assert belief.observations[0].source == 'failed_motion'


@pytest.mark.parametrize(('settings', 'message'), [
    ({'strategy': 'greedy'}, "strategy: 'greedy' is not one of maxce, entropy, random"),
    ({'strategy': 'maxce', 'p_wrong': 0.5}, r'p_wrong: must lie in \[0, 0.5\), got 0.5'),
    ({'strategy': 'maxce', 'objective': 'entropy'}, "objective: 'entropy' is not one of kl, cross_entropy"),
])
def test_unknown_strategy_or_objective_raises(settings: dict[str, str], message: str) -> None:
    belief = Belief(load_world('pr2_cabinet'))
    with pytest.raises(StrategyError, match=message):
        choose_action(belief, {'drawer': 0.0, 'key': 0.0}, rng=np.random.default_rng(0), **settings)


def test_score_candidates_rejects_an_unknown_objective() -> None:
    belief = Belief(load_world('pr2_cabinet'))
    with pytest.raises(StrategyError, match="objective: 'mutual' is not one of kl, cross_entropy, expected_entropy"):
        score_candidates(belief, np.zeros((1, 2)), objective='mutual')


@pytest.mark.parametrize(('count', 'current', 'message'), [
    (0, np.zeros(2), 'candidates: need a positive integer count, got 0'),
    (10, np.zeros(3), r'current configuration: expected shape \(2,\), got \(3,\)'),
])
def test_candidates_reject_bad_requests(count: int, current: np.ndarray, message: str) -> None:
    with pytest.raises(BeliefError, match=message):
        candidate_configurations(Belief(load_world('pr2_cabinet')), current, count=count,
                                 rng=np.random.default_rng(0))


def test_choose_action_needs_every_joint_position() -> None:
    with pytest.raises(BeliefError, match='configuration: lacks the position of key'):
        choose_action(Belief(load_world('pr2_cabinet')), {'drawer': 0.0}, strategy='maxce',
                      rng=np.random.default_rng(0))


def test_no_candidate_targets_the_inside_of_a_likely_border_bin() -> None:
    world = load_world('pr2_cabinet')
    seg = Segmentation.constant('key', 0.0, 3.1416, np.radians(1.0), 1e-3)
    border = seg.border_probability.copy()
    border[[92, 93]] = 0.95  # a border learned as two adjacent bins, as the detector often reports it
    belief = Belief(world, segmentations={'key': Segmentation('key', 0.0, 3.1416, np.radians(1.0), border)})
    configs = candidate_configurations(belief, np.zeros(2), count=4000, rng=np.random.default_rng(4))
    key_bins = np.floor(np.degrees(configs[configs[:, 1] != 0.0, 1])).astype(int)
    assert key_bins.size > 1500  # about half the candidates move the key
    assert not np.isin(key_bins, [92, 93]).any()
    assert np.isin(key_bins, [89, 90, 91, 94, 95, 96]).mean() > 0.15  # still crowded around the border
