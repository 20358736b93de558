"""The lockbox measures: KL from the truth by hand, joints opened, first step with every joint correct."""

from __future__ import annotations

import math

import pytest
from jointdep_core.measures import KL_FLOOR, opened_joints, solved_at, truth_kl
from jointdep_core.world import load_world


def test_kl_from_the_truth_is_the_sum_of_minus_log_the_true_sets_probability() -> None:
    posteriors = {'drawer': {'key': 0.8, 'independent': 0.2}, 'key': {'drawer': 0.25, 'independent': 0.75}}
    assert truth_kl(posteriors, {'drawer': 'key', 'key': 'independent'}) == pytest.approx(
        -math.log(0.8) - math.log(0.75))


def test_kl_of_a_set_the_belief_does_not_hold_is_the_floor() -> None:
    posteriors = {'door': {'handle': 0.6, 'dial': 0.3, 'independent': 0.1}}
    assert truth_kl(posteriors, {'door': 'dial+handle'}) == pytest.approx(-math.log(KL_FLOOR))


def test_opened_counts_the_swept_joints_and_every_joint_that_moved_since() -> None:
    world = load_world('lockbox_chain')
    start = {name: 0.0 for name in world.names}
    after = [start, {**start, 'bolt0': 3.0}, {**start, 'bolt0': 3.0, 'bolt1': 1e-4}, {**start, 'bolt0': 0.0,
                                                                                        'bolt1': 2.0}]
    assert opened_joints(world, ['bolt0'], after) == [1, 1, 1, 2]


def test_solved_at_is_the_first_step_with_every_joint_correct() -> None:
    assert solved_at([1, 3, 5, 4, 5], 5) == 2
    assert solved_at([1, 3, 4], 5) is None
