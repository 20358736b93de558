"""Master sets (pairs of masters), their prior and names, and answers with a reliability, against brute force."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jointdep_core.belief import Belief, BeliefError, classification_correct
from jointdep_core.hypotheses import Hypotheses, HypothesisError, format_candidate, parse_candidate
from jointdep_core.observations import Observation
from jointdep_core.prior import PriorError, dependency_prior, master_set_prior
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import score_candidates
from jointdep_core.world import World, load_world
from model_brute_force import (
    PENALTY, brute_exact_likelihood, brute_posterior, brute_prior, master_sets, random_case, random_observations,
    random_segmentations, small_joints,
)

# posterior_matrix of random_case(default_rng(0), 12) and its KL scores for 20 configurations, computed by the
# single-master code before master sets existed (9756548~1). max_masters 1 must reproduce the posterior bit
# for bit; the scores go through numpy's log and exp, whose last bit depends on the CPU's vector instructions
# (AVX-512 and AVX2 machines differ, the old and the new code agree bit for bit on each), so they get 1e-12.
PAPER_POSTERIOR = ['0x0.0p+0', '0x1.9f725555f1b19p-3', '0x1.58d8f0837b0adp-2', '0x1.d76de4d18c1c5p-2',
                   '0x1.5a18c55944a09p-3', '0x0.0p+0', '0x1.817ef5f24fa25p-5', '0x1.9161df4a89ddcp-1',
                   '0x1.3dce9ad57ecfbp-3', '0x1.54cdefa77d2d1p-3', '0x0.0p+0', '0x1.5b58dd60c100dp-1']
PAPER_SCORES = ['0x1.ded535c542b80p-7', '0x1.74df8c83462c0p-8', '0x1.7c02c5da4f780p-6', '0x1.571d01ba68000p-6',
                '0x1.7de5d4d086880p-8', '0x1.1bbd3cf9de9c0p-7', '0x1.077cf2df1d780p-6', '0x1.7de5d4d086880p-8',
                '0x1.17869ae58e740p-7', '0x1.c400315499600p-8', '0x1.74df8c83462c0p-8', '0x1.8d30b6ae957c0p-6',
                '0x1.be1410626d740p-4', '0x1.c214083027f00p-10', '0x1.830bc5c7df740p-6', '0x1.59fde78a71b28p-4',
                '0x1.ef4d8e0c084c0p-9', '0x1.4e6ffe07fd480p-7', '0x1.34a3c04da9dc8p-4', '0x1.e54e9d4c551c0p-9',
                '0x1.98438be97f600p-9', '0x1.d89cc6e6e0d10p-4', '0x1.000f7532d6260p-8', '0x1.45f2d2af12480p-7',
                '0x1.d2303f89c8c88p-4', '0x1.000f7532d6260p-8', '0x1.4e6ffe07fd480p-7', '0x1.4aaa250fb3f90p-4',
                '0x1.7ef0314e1b420p-8', '0x1.801936e867000p-12', '0x1.b3d3234f49440p-7', '0x1.83f85e40aeab0p-7',
                '0x1.5c3383366a000p-14', '0x1.bfbbb8d974c40p-4', '0x1.c97ce1c047c80p-8', '0x1.5c3383366a000p-14',
                '0x1.770f2919ad910p-4', '0x1.ee8301fbe3820p-8', '0x1.660cbe9128a00p-10', '0x1.beaf31cc45508p-4',
                '0x1.c97ce1c047c80p-8', '0x1.23ac86334a000p-14', '0x1.4aaa250fb3f90p-4', '0x1.dcd1fe8291d00p-10',
                '0x1.21fc8d58db340p-7', '0x1.138a9cb649d20p-3', '0x1.8709dd6ce2480p-8', '0x1.41aa9db222800p-12',
                '0x1.0a58ce46df5ecp-3', '0x1.f21dc811a5e80p-9', '0x1.5c0e677f58680p-7', '0x1.f41029868b640p-6',
                '0x1.9061192c1d920p-8', '0x1.068393bc3d800p-7', '0x1.c989fb6d7bd48p-4', '0x1.000f7532d6260p-8',
                '0x1.46ee32eb85940p-7', '0x1.b6b756c4ec300p-7', '0x1.bda0b319616a0p-8', '0x1.14c626c8d7080p-7']


def sharp_borders(world: World) -> dict[str, Segmentation]:
    """A certain border at both ends of every feedback range, 1e-3 in every other bin."""
    segmentations = {}
    for joint in world.joints:
        constant = Belief(world).segmentation(joint.name)
        border = np.full(constant.bins, 1e-3)
        for band in joint.feedback:
            border[constant.bin_of(np.array([band.lower, band.upper]))] = 1.0
        segmentations[joint.name] = Segmentation(joint.name, constant.lower, constant.upper, constant.bin_width,
                                                 border)
    return segmentations


def last_two_uncertain(rng: np.random.Generator, count: int, joints: int) -> list[Observation]:
    """Random observations where only the last two answers of each joint can be wrong."""
    plain = random_observations(rng, count, joints=joints)
    result = []
    for index, observation in enumerate(plain):
        later = sum(other.joint == observation.joint for other in plain[index + 1:])
        p_wrong = float(rng.uniform(0.05, 0.4)) if later < 2 else 0.0
        result.append(Observation(observation.step, observation.joint, observation.locked, observation.positions,
                                  'test', p_wrong=p_wrong))
    return result


# --- names and layout -------------------------------------------------------------------------------

def test_columns_are_singles_then_pairs_in_world_order_then_independence() -> None:
    hypotheses = Hypotheses(('a', 'b', 'c', 'd'), 2)
    assert hypotheses.labels() == ('a', 'b', 'c', 'd', 'a+b', 'a+c', 'a+d', 'b+c', 'b+d', 'c+d', 'independent')
    assert hypotheses.possible(1).tolist() == [True, False, True, True, False, True, True, False, False, True, True]
    assert hypotheses.containing(2).tolist() == [2, 5, 7, 9]
    assert Hypotheses(('a', 'b', 'c'), 1).labels() == ('a', 'b', 'c', 'independent')


def test_candidate_names_round_trip_in_world_order() -> None:
    names = ('door', 'handle', 'dial')
    assert format_candidate({'dial', 'handle'}, names) == 'handle+dial'
    assert format_candidate('dial', names) == 'dial'
    assert format_candidate(None, names) == format_candidate(frozenset(), names) == 'independent'
    assert parse_candidate('handle+dial') == frozenset({'handle', 'dial'})
    assert parse_candidate('independent') is None


@pytest.mark.parametrize(('call', 'message'), [
    (lambda: parse_candidate('a+'), r"candidate: 'a\+' is not a joint name"),
    (lambda: parse_candidate('a+a'), r"candidate: 'a\+a' is not a joint name"),
    (lambda: format_candidate({'lid'}, ('door',)), "master set: unknown joint 'lid'; known joints: door"),
    (lambda: Hypotheses(('a', 'b'), 3), 'max_masters: must be 1 .* or 2, got 3'),
    (lambda: Hypotheses(('a+b', 'c'), 2), r"joint name 'a\+b': a master set name joins names"),
])
def test_bad_names_and_settings_raise(call: object, message: str) -> None:
    with pytest.raises(HypothesisError, match=message):
        call()  # type: ignore[operator]


def test_belief_reports_a_bad_max_masters_as_belief_error() -> None:
    with pytest.raises(BeliefError, match='max_masters: must be 1 .* or 2, got 0'):
        Belief(small_joints(), max_masters=0)
    with pytest.raises(BeliefError, match=r'extra_master_penalty: must lie in \(0, 1\], got 0.0'):
        Belief(small_joints(), extra_master_penalty=0.0)


# --- prior ------------------------------------------------------------------------------------------

def test_master_set_prior_equals_the_plain_loop_and_without_pairs_eq_9() -> None:
    joints = small_joints(4)
    positions = np.array([joint.position for joint in joints])
    pairs = Hypotheses(tuple(joint.name for joint in joints), 2).pairs
    np.testing.assert_allclose(master_set_prior(positions, pairs, extra_master_penalty=PENALTY),
                               brute_prior(joints, 2), rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(master_set_prior(positions, pairs[:0]), dependency_prior(positions))


def test_pairs_holding_a_master_never_outweigh_it_by_more_than_the_penalty() -> None:
    rng = np.random.default_rng(4)
    positions = rng.uniform(-1.0, 1.0, (6, 3))
    hypotheses = Hypotheses(tuple(f'j{n}' for n in range(6)), 2)
    prior = master_set_prior(positions, hypotheses.pairs, extra_master_penalty=0.25)
    np.testing.assert_allclose(prior.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(prior[:, -1], 0.7)
    for slave in range(6):
        assert np.all(prior[slave, ~hypotheses.possible(slave)] == 0.0)
        for master in range(6):
            if master != slave:
                holding = hypotheses.containing(master)[1:]
                assert prior[slave, holding].sum() <= 0.25 * prior[slave, master] + 1e-15


def test_master_set_prior_rejects_bad_pairs_and_penalty() -> None:
    positions = np.eye(3)
    with pytest.raises(PriorError, match=r'extra master penalty: must lie in \(0, 1\], got 1.5'):
        master_set_prior(positions, np.array([[0, 1]]), extra_master_penalty=1.5)
    with pytest.raises(PriorError, match=r'master pairs: need two different joints out of 3, got \[\[0, 0\]\]'):
        master_set_prior(positions, np.array([[0, 0]]))


# --- the paper's model is unchanged -------------------------------------------------------------------

def test_max_masters_one_reproduces_the_single_master_model_bit_for_bit() -> None:
    rng = np.random.default_rng(0)
    case = random_case(rng, 12, max_masters=1, alpha=(0.1, 0.1), independent_alpha=(0.1, 0.1))
    assert [float(value).hex() for value in case.belief.posterior_matrix().ravel()] == PAPER_POSTERIOR
    configs = rng.uniform(0.0, 1.0, (20, 3))
    scores = score_candidates(case.belief, configs, objective='kl')
    np.testing.assert_allclose(scores.ravel(), [float.fromhex(value) for value in PAPER_SCORES], rtol=0, atol=1e-12)


# --- pairs ------------------------------------------------------------------------------------------

def test_posterior_names_pairs_in_world_order_and_never_the_joint_itself() -> None:
    belief = Belief(load_world('lockbox_two_masters'))
    posterior = belief.posterior('bolt2')
    assert list(posterior)[-1] == 'independent' and 'bolt1+bolt3' in posterior and 'bolt3+bolt1' not in posterior
    assert not any('bolt2' in parse_candidate(label) for label in posterior if label != 'independent')  # type: ignore[operator]
    assert len(posterior) == 4 + 6 + 1
    assert sum(posterior.values()) == pytest.approx(1.0, abs=1e-12)


def test_safe_door_is_found_to_need_handle_and_dial() -> None:
    world = load_world('safe')
    belief = Belief(world, segmentations=sharp_borders(world))
    handle, dial = math.radians(85.0), math.radians(130.0)
    answers = [(0.0, 0.0, True)] + 3 * [(handle, 0.0, True), (0.0, dial, True), (handle, dial, False)]
    for step, (h, d, locked) in enumerate(answers):
        belief.add(Observation(step, 'door', locked, {'door': 0.0, 'handle': h, 'dial': d}, 'test'))
    posterior = belief.posterior('door')
    assert posterior['handle+dial'] > 0.5
    assert posterior['handle+dial'] > 2.0 * max(posterior['handle'], posterior['dial'], posterior['independent'])
    assert classification_correct(belief, world.truth()) == 3
    single = Belief(world, segmentations=sharp_borders(world), max_masters=1)
    single.extend(belief.observations)
    assert classification_correct(single, world.truth()) == 2          # the paper's model cannot hold the pair


def test_a_single_master_stays_ahead_of_its_pairs_when_the_data_need_one() -> None:
    world = load_world('lockbox_chain')
    belief = Belief(world, segmentations=sharp_borders(world))
    up = math.radians(170.0)
    for step, (position, locked) in enumerate([(0.0, True), (up, False), (0.0, True), (up, False)]):
        config = {name: 0.0 for name in world.names} | {'bolt0': position}
        belief.add(Observation(step, 'bolt1', locked, config, 'test'))
    posterior = belief.posterior('bolt1')
    assert posterior['bolt0'] > 0.5
    assert posterior['bolt0'] > 4.0 * sum(p for label, p in posterior.items() if '+' in label)


def test_classification_accepts_master_sets_and_counts_too_large_sets_as_not_found() -> None:
    world = load_world('lockbox_two_masters')
    assert classification_correct(Belief(world), world.truth()) == 0
    assert classification_correct(Belief(world), {name: None for name in world.names}) == 5
    assert classification_correct(Belief(world, max_masters=1), world.truth_labels() | {'bolt2': None}) == 1
    with pytest.raises(BeliefError, match="truth: master .* of 'bolt2' is not another joint"):
        classification_correct(Belief(world), {**world.truth(), 'bolt2': frozenset({'bolt2', 'bolt1'})})


def test_a_copy_is_independent_of_the_original() -> None:
    case = random_case(np.random.default_rng(3), 8, max_masters=2, joints=4)
    before = case.belief.posterior_matrix()
    copy = case.belief.copy()
    copy.extend(random_observations(np.random.default_rng(4), 5, joints=4))
    np.testing.assert_array_equal(case.belief.posterior_matrix(), before)
    fresh = Belief(case.joints, segmentations={name: case.belief.segmentation(name) for name in case.belief.names})
    fresh.extend(copy.observations)
    np.testing.assert_allclose(copy.posterior_matrix(), fresh.posterior_matrix(), atol=1e-12)


def test_moved_locked_equals_the_columns_of_hypothesis_locked() -> None:
    case = random_case(np.random.default_rng(5), 14, max_masters=2, joints=4)
    current = np.array([0.2, 0.5, 0.7, 0.9])
    positions = np.linspace(0.0, 1.0, 7)
    for joint in range(4):
        configs = np.tile(current, (positions.size, 1))
        configs[:, joint] = positions
        columns = case.belief.hypotheses.containing(joint)
        full = case.belief.hypothesis_locked(configs)[:, :, columns]
        moved = case.belief.moved_locked(current, joint, positions)
        possible = np.stack([case.belief.hypotheses.possible(slave)[columns] for slave in range(4)])
        np.testing.assert_allclose(moved[:, possible], full[:, possible], rtol=0.0, atol=1e-12)


# --- unreliable answers -------------------------------------------------------------------------------

@pytest.mark.parametrize(('seed', 'max_masters', 'count'), [(0, 1, 3), (1, 1, 3), (2, 2, 4), (3, 2, 4)])
def test_unreliable_answers_follow_the_soft_count_rule(seed: int, max_masters: int, count: int) -> None:
    rng = np.random.default_rng(seed)
    joints = small_joints(count)
    segmentations = random_segmentations(rng, count)
    observations = [Observation(o.step, o.joint, o.locked, o.positions, 'test', p_wrong=float(rng.uniform(0, 0.45)))
                    for o in random_observations(rng, 14, joints=count)]
    belief = Belief(joints, segmentations=segmentations, max_masters=max_masters)
    belief.extend(observations)
    borders = {name: list(s.border_probability) for name, s in segmentations.items()}
    np.testing.assert_allclose(belief.posterior_matrix(), brute_posterior(joints, observations, borders, max_masters),
                               rtol=0.0, atol=1e-9)


@pytest.mark.parametrize(('seed', 'max_masters', 'count'), [(10, 1, 3), (11, 2, 3), (12, 2, 4)])
def test_posterior_is_exact_when_only_the_last_two_answers_of_a_joint_can_be_wrong(
        seed: int, max_masters: int, count: int) -> None:
    rng = np.random.default_rng(seed)
    joints = small_joints(count)
    segmentations = random_segmentations(rng, count)
    observations = last_two_uncertain(rng, 13, count)
    belief = Belief(joints, segmentations=segmentations, max_masters=max_masters)
    belief.extend(observations)
    borders = {name: list(s.border_probability) for name, s in segmentations.items()}
    exact = brute_posterior(joints, observations, borders, max_masters, exact=True)
    np.testing.assert_allclose(belief.posterior_matrix(), exact, rtol=0.0, atol=1e-9)


def test_predictive_is_exact_when_only_the_newest_answer_of_each_joint_can_be_wrong() -> None:
    rng = np.random.default_rng(21)
    joints = small_joints(4)
    segmentations = random_segmentations(rng, 4)
    plain = random_observations(rng, 12, joints=4)
    newest = {o.joint: o.step for o in plain}
    observations = [Observation(o.step, o.joint, o.locked, o.positions, 'test',
                                p_wrong=0.3 if newest[o.joint] == o.step else 0.0) for o in plain]
    belief = Belief(joints, segmentations=segmentations)
    belief.extend(observations)
    borders = {name: list(s.border_probability) for name, s in segmentations.items()}
    configs = rng.uniform(0.0, 1.0, (4, 4))
    predicted = belief.hypothesis_locked(configs)
    for row, config in enumerate(configs):
        probe = Observation(99, 'j1', True, {f'j{n}': float(config[n]) for n in range(4)})
        for column, members in enumerate(master_sets(4, 2)):
            if 1 in members:
                continue
            masters = tuple(f'j{i}' for i in members)
            expected = (brute_exact_likelihood('j1', masters, [*observations, probe], borders)
                        / brute_exact_likelihood('j1', masters, observations, borders))
            assert predicted[row, 1, column] == pytest.approx(expected, abs=1e-9), (row, members)


def test_an_unreliable_contradiction_moves_the_belief_less_than_a_certain_one() -> None:
    world = load_world('pr2_cabinet')
    beliefs = []
    for p_wrong in (0.0, 0.2):
        belief = Belief(world)
        belief.add(Observation(0, 'drawer', False, {'drawer': 0.0, 'key': 0.2}, 'test'))
        before = belief.posterior('drawer')['key']
        belief.add(Observation(1, 'drawer', True, {'drawer': 0.0, 'key': 1.4}, 'test', p_wrong=p_wrong))
        beliefs.append(belief.posterior('drawer')['key'])
    assert beliefs[0] > beliefs[1] > before
