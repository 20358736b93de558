"""The feedback is physical: change points at the feedback range ends, force scales with friction, locks push back."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from jointdep_core.changepoint import BayesianDetector, detect_motion
from jointdep_core.world import Joint, World, load_world
from numpy.typing import NDArray

from jointdep_sim.hand import rotate_back
from jointdep_sim.simulation import Simulation

TWO_DEGREES = math.radians(2.0)
LIMIT_ZONE = math.radians(7.0)   # the speed ramps at the turning points (4.3 degrees) and 2 degrees more


def _with_feedback_friction(world: World, joint: str, factor: float) -> World:
    """`world` with the friction of every feedback range of `joint` multiplied by `factor`."""
    changed = tuple(
        replace(j, feedback=tuple(replace(band, friction=band.friction * factor) for band in j.feedback))
        if j.name == joint else j for j in world.joints)
    return World(world.name, changed, world.locks)


def _assert_at_feedback_ends(where: NDArray[np.float64], going: NDArray[np.float64], key: Joint,
                             tolerance: float) -> None:
    """Every feedback range end has a change point within `tolerance` in both directions of travel;
    every change point is near a feedback end or in the speed ramps at the joint limits."""
    ends = np.array([end for band in key.feedback for end in (band.lower, band.upper)])
    for end in ends:
        for direction in (1.0, -1.0):
            near = np.abs(where - end)[going == direction]
            assert near.size and near.min() <= tolerance, (end, direction, np.degrees(where))
    for q in where:
        at_end = np.abs(ends - q).min() <= tolerance
        at_limit = min(q - key.lower, key.upper - q) <= LIMIT_ZONE
        assert at_end or at_limit, np.degrees(where)


@pytest.mark.parametrize('seed', [3, 11])
def test_key_sweep_change_points_lie_at_the_feedback_range_ends(seed: int) -> None:
    world = load_world('pr2_cabinet')
    key = world.joint('key')
    with Simulation(world, seed=seed) as sim:
        profile = sim.sweep('key')
    assert profile.reached
    with np.errstate(all='ignore'):   # the detector's log-space sums overflow harmlessly on long signals
        starts = BayesianDetector(expected_length=500.0).fit(profile.force).predict()
    _assert_at_feedback_ends(profile.position[starts], np.sign(profile.velocity[starts]), key, TWO_DEGREES)
    # the paper's pipeline: virtual friction (eq. 10), one value per degree travelled
    degree = math.radians(1.0)
    changes = detect_motion(profile.t, profile.position, profile.velocity, profile.force,
                            bins=(key.lower, degree), expected_length=20.0)
    where = changes.position[changes.change_points]
    going = np.sign(np.interp(changes.t[changes.change_points], profile.t, profile.velocity))
    _assert_at_feedback_ends(where, going, key, TWO_DEGREES)


def _cruise_force(sim: Simulation, joint: str, lower: float, upper: float) -> tuple[float, float]:
    """Mean measured effort while sweeping up through (lower, upper) at cruise speed, and down through it."""
    profile = sim.sweep(joint)
    inside = (profile.position > lower) & (profile.position < upper)
    fast = np.abs(profile.velocity) > 0.9 * sim.velocities[1]
    up = profile.force[inside & fast & (profile.velocity > 0)]
    down = profile.force[inside & fast & (profile.velocity < 0)]
    assert up.size > 50 and down.size > 50
    return float(up.mean()), float(down.mean())


def test_doubling_a_ranges_friction_doubles_the_measured_force_there() -> None:
    world = load_world('pr2_cabinet')
    band = world.joint('key').feedback[0]
    margin = math.radians(3.0)
    with Simulation(world, seed=4) as sim:
        base_in = _cruise_force(sim, 'key', band.lower + margin, band.upper - margin)
        base_out = _cruise_force(sim, 'key', 0.3, band.lower - margin)
    with Simulation(_with_feedback_friction(world, 'key', 2.0), seed=4) as sim:
        double_in = _cruise_force(sim, 'key', band.lower + margin, band.upper - margin)
        double_out = _cruise_force(sim, 'key', 0.3, band.lower - margin)
    assert base_in[0] == pytest.approx(band.friction, rel=0.05)
    assert base_in[1] == pytest.approx(-band.friction, rel=0.05)
    for base, double in zip(base_in, double_in, strict=True):
        assert double / base == pytest.approx(2.0, rel=0.05)
    for base, double in zip(base_out, double_out, strict=True):
        assert double / base == pytest.approx(1.0, rel=0.05)


def test_pushing_the_locked_drawer_meets_the_effort_limit_and_fails() -> None:
    with Simulation(load_world('pr2_cabinet'), seed=5, force_limit=30.0) as sim:
        assert sim.locked('drawer')
        sim.begin_move({'drawer': 0.3})
        chunks = []
        while sim.moving:
            chunks.append(sim.step(1))
        result = sim.result
    assert result is not None and not result.reached
    assert 'drawer' in result.message and 'blocked' in result.message
    assert abs(result.configuration['drawer']) <= 1e-3
    pulled = -np.concatenate([chunk.force[:, 0] for chunk in chunks])   # drawer axis is -x, wrist parallel
    assert pulled[:5].mean() < 15.0                    # it rises ...
    assert pulled[-20:].mean() == pytest.approx(30.0, rel=0.02)   # ... to the limit
    assert pulled.max() < 30.0 * 1.05


def test_the_measured_force_is_the_resistance_not_the_command() -> None:
    """While a free drawer cruises the controller's command varies; the measured force is its friction."""
    world = load_world('pr2_cabinet')
    with Simulation(world, seed=6, configuration={'key': 1.45}, force_noise=0.2) as sim:
        profile = sim.sweep('drawer')
    middle = (profile.position > 0.05) & (profile.position < 0.30)    # away from the speed ramps
    up = profile.force[middle & (profile.velocity > 0)]
    assert up.mean() == pytest.approx(world.joint('drawer').friction, rel=0.02)
    assert up.std() == pytest.approx(0.2, rel=0.2)       # the sensor noise, nothing copied exactly


def test_the_wrench_is_expressed_in_the_rotating_wrist_frame() -> None:
    """Turning a door, the hand's wrench is constant in the wrist frame; in the world frame it turns."""
    with Simulation(load_world('cupboard_with_handle'), force_noise=0.0, torque_noise=0.0,
                    configuration={'handle': 1.5708}) as sim:
        sim.begin_move({'door': 1.5})
        sim.step(300)
        steps = [(sim.step(1), sim.configuration()['door']) for _ in range(700)]
    force = np.vstack([samples.force for samples, _ in steps])
    torque = np.vstack([samples.torque for samples, _ in steps])
    angles = np.array([angle for _, angle in steps])
    assert angles[-1] - angles[0] > 0.9
    assert np.abs(force - force.mean(axis=0)).max() < 0.02
    assert torque[:, 2].mean() == pytest.approx(1.0, rel=0.02)   # the door's friction about its z axis
    in_world = rotate_back(force, np.array([0.0, 0.0, 1.0]), -angles)
    assert np.abs(in_world - in_world.mean(axis=0)).max() > 0.3
