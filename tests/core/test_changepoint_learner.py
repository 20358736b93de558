"""JointProfileLearner: the per-motion change-point pipeline shared by cpd_node and the experiment."""

from __future__ import annotations

import numpy as np
import pytest

from jointdep_core.changepoint import ChangePointError, JointProfileLearner
from jointdep_core.world import load_world

KEY = load_world('pr2_cabinet').joint('key')  # revolute 0..pi, 1 degree bins
STEP = np.radians(72.3)  # friction 0.05 -> 0.30 N m here (mid-bin 72)


def _motion(start: float, goal: float, *, speed: float = 0.5, rate: float = 1000.0, seed: int = 0):
    """1 kHz samples of a motion that accelerates for 0.2 s (inertia force 0.5 N m), then cruises."""
    rng = np.random.default_rng(seed)
    direction = np.sign(goal - start)
    ramp = 0.2
    duration = ramp + (abs(goal - start) - 0.5 * speed * ramp) / speed
    t = np.arange(0.0, duration, 1.0 / rate)
    v = speed * np.minimum(t / ramp, 1.0)
    x = start + direction * np.where(t < ramp, 0.5 * speed * t ** 2 / ramp, 0.5 * speed * ramp + speed * (t - ramp))
    friction = np.where(x >= STEP, 0.30, 0.05)
    force = direction * (friction + np.where(t < ramp, 0.5, 0.0)) + rng.normal(0.0, 0.005, t.shape)
    return t, x, direction * v, force


@pytest.mark.parametrize(('start', 'goal'), [(0.0, np.pi), (np.pi, 0.0)])
def test_learner_finds_the_friction_step_and_ignores_the_acceleration(start: float, goal: float) -> None:
    learner = JointProfileLearner(KEY, steady_fraction=0.95)  # the test's motion accelerates for 0.2 s
    learner.add_motion(*_motion(start, goal))
    border = learner.segmentation().border_probability
    q = int(np.degrees(STEP))
    assert border[q - 1:q + 1].sum() > 0.8
    elsewhere = np.delete(border, [q - 1, q])
    assert elsewhere.max() < 0.2
    assert learner.motions == 1


def test_without_the_steady_filter_the_acceleration_shows_as_a_border() -> None:
    learner = JointProfileLearner(KEY, steady_fraction=0.0)
    learner.add_motion(*_motion(0.0, np.pi))
    border = learner.segmentation().border_probability
    assert border[:4].max() > 0.5


def test_motions_merge_and_untraversed_bins_keep_the_prior() -> None:
    learner = JointProfileLearner(KEY, prior=0.07)
    learner.add_motion(*_motion(0.0, 1.6, seed=1))
    learner.add_motion(*_motion(1.6, 0.0, seed=2))
    seg = learner.segmentation()
    assert seg.border_probability[int(np.degrees(STEP)) - 1:int(np.degrees(STEP)) + 1].sum() > 0.8
    np.testing.assert_allclose(seg.border_probability[100:], 0.07)
    assert learner.motions == 2


def test_a_bad_steady_fraction_is_rejected() -> None:
    with pytest.raises(ChangePointError, match=r'steady_fraction must lie in \[0, 1\), got 1.5'):
        JointProfileLearner(KEY, steady_fraction=1.5)



def test_the_relative_noise_floor_ignores_a_short_small_transient_of_an_averaged_signal() -> None:
    from jointdep_core.changepoint import BayesianDetector, NormalGammaPrior

    rng = np.random.default_rng(4)
    signal = np.r_[np.full(5, 1.08), np.full(115, 1.0)] + rng.normal(0.0, 1e-3, 120)  # 8 % for 5 bins, tiny noise
    plain = BayesianDetector(expected_length=30.0).fit(signal)
    floored = BayesianDetector(expected_length=30.0,
                               prior=NormalGammaPrior.empirical(signal, relative_noise_floor=0.1, alpha=30.0))
    floored.fit(signal)
    assert plain.change_probability.max() > 0.9
    assert floored.change_probability.max() < 0.2
    with pytest.raises(ChangePointError, match='relative_noise_floor must be finite and >= 0, got -1'):
        NormalGammaPrior.empirical(signal, relative_noise_floor=-1.0)


def test_a_short_motion_ending_next_to_a_known_border_does_not_dilute_it() -> None:
    learner = JointProfileLearner(KEY)
    learner.add_motion(*_motion(0.0, np.pi))
    q = int(np.degrees(STEP))
    before = learner.segmentation().border_probability[q - 1:q + 1].sum()
    learner.add_motion(*_motion(np.radians(40.0), STEP + np.radians(1.5), seed=5))  # stops 1.5 degrees past it
    after = learner.segmentation().border_probability
    assert before > 0.9
    assert after[q - 1:q + 1].sum() > 0.9
    assert after[45:q - 4].max() < 0.2  # the bins it crossed well inside still have no border
