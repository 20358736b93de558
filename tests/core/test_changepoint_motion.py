"""Virtual friction (eq. 10) and joint-space borders on a joint simulated from its equations of motion."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from jointdep_core.changepoint import (MotionProfile, ProfileError, SegmentationBuilder, applied_force, detect_motion,
                                       virtual_friction)

# Friction levels (N) of a prismatic joint: 5 N, 12 N on [0.1025, 0.2025) m, 5 N again; borders mid-bin of 5 mm bins.
BORDERS = (0.1025, 0.2025)
LEVELS = (5.0, 12.0, 5.0)
BIN = 0.005


def _friction_at(x: float) -> float:
    return LEVELS[int(np.searchsorted(BORDERS, x, side='right'))]


def _simulate(start: float, goal: float, speed: float, *, mass: float = 2.0, wobble: float = 0.0,
              noise: float = 0.0, seed: int = 0) -> MotionProfile:
    """Velocity-controlled (PI) motion, M x'' = F - f(x) sign(x'), Coulomb friction with sticking.

    Euler steps at 10 kHz, samples at 1 kHz.
    """
    rng = np.random.default_rng(seed)
    direction = 1.0 if goal > start else -1.0
    dt, every = 1e-4, 10
    x, v, integral, t = start, 0.0, 0.0, 0.0
    rows = []
    step = 0
    while direction * (goal - x) > 0.0:
        target = direction * speed * (1.0 + wobble * np.sin(2.0 * np.pi * 0.5 * t))
        error = target - v
        integral += error * dt
        force = 40.0 * mass * error + 400.0 * mass * integral
        if step % every == 0:
            rows.append((t, x, v, force + noise * rng.normal()))
        resistance = _friction_at(x)
        if v == 0.0 and abs(force) <= resistance:
            acceleration = 0.0
        else:
            moving = np.sign(v) if v != 0.0 else np.sign(force)
            acceleration = (force - resistance * moving) / mass
        new_v = v + acceleration * dt
        v = 0.0 if v != 0.0 and np.sign(new_v) != np.sign(v) else new_v
        x += v * dt
        t += dt
        step += 1
    data = np.array(rows)
    return MotionProfile(t=data[:, 0], position=data[:, 1], velocity=data[:, 2], force=data[:, 3])


def _away_from_borders(position: NDArray[np.float64], margin: float) -> NDArray[np.bool_]:
    return np.min(np.abs(position[:, None] - np.array(BORDERS)[None, :]), axis=1) > margin


def test_virtual_friction_is_piecewise_constant_at_the_simulated_levels() -> None:
    profile = _simulate(0.0, 0.3, 0.05)
    result = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    truth = np.array([_friction_at(x) for x in result.position])
    settled = _away_from_borders(result.position, 0.002) & (result.position > 0.005)
    assert settled.sum() > 0.9 * result.friction.shape[0]
    np.testing.assert_allclose(result.friction[settled], truth[settled], rtol=0.05)
    assert result.dropped_still >= 1  # the joint starts at rest
    assert result.dropped_nonfinite == 0


def test_virtual_friction_needs_the_mass_when_the_motion_accelerates() -> None:
    profile = _simulate(0.0, 0.3, 0.05, mass=20.0, wobble=0.6)
    settled_with = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=20.0)
    keep = _away_from_borders(settled_with.position, 0.002) & (settled_with.position > 0.01)
    truth = np.array([_friction_at(x) for x in settled_with.position])
    np.testing.assert_allclose(settled_with.friction[keep], truth[keep], rtol=0.05)
    without = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=0.0)
    assert np.max(np.abs(without.friction[keep] / truth[keep] - 1.0)) > 0.2


def test_noisy_friction_levels_match_within_five_percent() -> None:
    profile = _simulate(0.0, 0.3, 0.05, noise=0.5, seed=4)
    result = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    for low, high, level in ((0.01, 0.1, 5.0), (0.105, 0.2, 12.0), (0.205, 0.3, 5.0)):
        inside = (result.position > low) & (result.position < high)
        assert np.median(result.friction[inside]) == pytest.approx(level, rel=0.05)


def test_non_finite_samples_are_dropped_and_counted() -> None:
    profile = _simulate(0.0, 0.05, 0.05)
    force = profile.force.copy()
    velocity = profile.velocity.copy()
    force[[100, 200]] = np.nan
    velocity[300] = np.inf
    result = virtual_friction(profile.t, profile.position, velocity, force, mass=2.0)
    assert result.dropped_nonfinite == 3
    assert np.all(np.isfinite(result.friction))
    clean = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    assert result.friction.shape[0] == clean.friction.shape[0] - 3


def test_still_samples_are_dropped_and_counted() -> None:
    t = np.arange(6) * 0.01
    position = np.array([0.0, 0.0, 0.0, 0.001, 0.002, 0.003])
    result = virtual_friction(t, position, np.zeros(6), np.full(6, 2.0), min_speed=0.01)
    assert result.dropped_still == 2
    np.testing.assert_allclose(result.friction, [2.0, 2.0, 2.0])


def test_backward_motion_gives_positive_friction() -> None:
    profile = _simulate(0.3, 0.0, 0.05)
    result = virtual_friction(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    settled = _away_from_borders(result.position, 0.002) & (result.position < 0.295)
    truth = np.array([_friction_at(x) for x in result.position])
    np.testing.assert_allclose(result.friction[settled], truth[settled], rtol=0.05)


@pytest.mark.parametrize(('call', 'match'), [
    (lambda: virtual_friction(np.array([0.0, 0.1, 0.1]), np.zeros(3), np.zeros(3), np.zeros(3)),
     r'time must increase: sample 2 has t=0.1 after t=0.1'),
    (lambda: virtual_friction(np.zeros(3), np.zeros(2), np.zeros(3), np.zeros(3)), 'must be 1-D of one length'),
    (lambda: virtual_friction(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), mass=-1.0), 'mass must be'),
    (lambda: virtual_friction(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), min_speed=0.0), 'min_speed'),
])
def test_bad_motion_arrays_are_rejected(call: object, match: str) -> None:
    with pytest.raises(ProfileError, match=match):
        call()  # type: ignore[operator]


def test_applied_force_projects_or_sums_the_components() -> None:
    wrench = np.array([[1.0, 2.0, 3.0], [0.0, -4.0, 0.0]])
    np.testing.assert_allclose(applied_force(wrench, axis=np.array([0.0, 2.0, 0.0])), [2.0, -4.0])
    np.testing.assert_allclose(applied_force(wrench, mode='sum'), [6.0, -4.0])
    with pytest.raises(ProfileError, match='needs the motion axis'):
        applied_force(wrench)
    with pytest.raises(ProfileError, match='finite non-zero vector of 3'):
        applied_force(wrench, axis=np.zeros(3))
    with pytest.raises(ProfileError, match="'project' or 'sum'"):
        applied_force(wrench, mode='norm')  # type: ignore[arg-type]
    with pytest.raises(ProfileError, match=r'\(n, k\) array'):
        applied_force(np.zeros(3), mode='sum')


def _border_bins(builder: SegmentationBuilder) -> list[int]:
    border = builder.segmentation().border_probability
    return sorted(int(q) for q in np.argsort(border)[-2:])


@pytest.mark.parametrize(('start', 'goal', 'speed'), [(0.0, 0.3, 0.03), (0.0, 0.3, 0.08), (0.3, 0.0, 0.03),
                                                      (0.3, 0.0, 0.08)])
def test_borders_land_in_the_bins_of_the_friction_changes(start: float, goal: float, speed: float) -> None:
    profile = _simulate(start, goal, speed, noise=0.5, seed=int(speed * 100))
    changes = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    builder = SegmentationBuilder('drawer', 0.0, 0.3, bin_width=BIN, prior=0.0)
    builder.add_motion(changes.position, changes.change_probability)
    border = builder.segmentation().border_probability
    expected = [int(b / BIN) for b in BORDERS]
    assert _border_bins(builder) == expected
    others = np.delete(border, expected)
    assert border[expected].min() > 1.5 * others.max()
    # MAP change points: each border found within 0.5 mm, nothing elsewhere (the one interval that
    # straddles a border has a mixed friction level, so a border may come as two adjacent starts).
    distance = np.abs(changes.position[changes.change_points][:, None] - np.array(BORDERS)[None, :])
    assert np.all(distance.min(axis=1) < 0.5e-3)
    assert np.all(distance.min(axis=0) < 0.5e-3)


def test_two_half_sweeps_merge_into_the_segmentation_of_one_full_sweep() -> None:
    profile = _simulate(0.0, 0.3, 0.05, noise=0.5, seed=8)
    middle = int(np.searchsorted(profile.position, 0.15))
    full = SegmentationBuilder('drawer', 0.0, 0.3, bin_width=BIN, prior=0.02)
    halves = SegmentationBuilder('drawer', 0.0, 0.3, bin_width=BIN, prior=0.02)
    whole = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    full.add_motion(whole.position, whole.change_probability)
    for part in (slice(0, middle + 1), slice(middle, None)):
        changes = detect_motion(profile.t[part], profile.position[part], profile.velocity[part], profile.force[part],
                                mass=2.0)
        halves.add_motion(changes.position, changes.change_probability)
    merged, single = halves.segmentation(), full.segmentation()
    np.testing.assert_allclose(merged.border_probability, single.border_probability, atol=2e-3)
    assert _border_bins(halves) == _border_bins(full) == [int(b / BIN) for b in BORDERS]
    assert abs(merged.samples - single.samples) <= 1


def test_detect_motion_rejects_a_motion_without_movement() -> None:
    t = np.arange(5) * 0.01
    with pytest.raises(ProfileError, match=r'0 moving intervals, need >= 2 \(1 non-finite samples, 3 still'):
        detect_motion(t, np.zeros(5), np.zeros(5), np.array([1.0, 1.0, np.nan, 1.0, 1.0]))


@pytest.mark.parametrize(('start', 'goal'), [(0.0, 0.3), (0.3, 0.0)])
def test_detecting_per_bin_traversal_keeps_sharp_borders_sharp_in_joint_space(start: float, goal: float) -> None:
    profile = _simulate(start, goal, 0.03, noise=0.5, seed=3)
    per_sample = SegmentationBuilder('drawer', 0.0, 0.3, bin_width=BIN, prior=0.0)
    changes = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=2.0)
    per_sample.add_motion(changes.position, changes.change_probability)
    per_bin = SegmentationBuilder('drawer', 0.0, 0.3, bin_width=BIN, prior=0.0)
    binned = detect_motion(profile.t, profile.position, profile.velocity, profile.force, mass=2.0,
                           bins=(0.0, BIN), expected_length=20.0)
    per_bin.add_motion(binned.position, binned.change_probability)
    assert binned.position.shape[0] <= 0.3 / BIN + 1  # one value per traversed bin
    # ~170 samples per bin at 0.03 m/s: eq. 7 over raw samples dilutes a certain border to < 2 %
    assert per_sample.segmentation().border_probability.max() < 0.02
    border = per_bin.segmentation().border_probability
    for edge in BORDERS:  # the border lies mid-bin, so its mass may split over the two bins around it
        q = int(edge / BIN)
        assert border[q - 1:q + 1].sum() > 0.8
    # After the 12 -> 5 N drop the PI controller overshoots for ~10 mm, which may show as a second
    # change a few bins on; nothing farther than 3 bins from a true border.
    near = np.zeros(border.shape[0], dtype=bool)
    for edge in BORDERS:
        near[int(edge / BIN) - 3:int(edge / BIN) + 3] = True
    assert border[~near].max() < 0.2


def test_per_bin_detection_rejects_a_bad_bin_layout() -> None:
    profile = _simulate(0.0, 0.05, 0.05)
    with pytest.raises(ProfileError, match='bins must be a finite lower edge and a positive bin width'):
        detect_motion(profile.t, profile.position, profile.velocity, profile.force, bins=(0.0, 0.0))
