"""The Simulation API: moves in order with one retry, cancel, determinism, the profile CSV, and its errors."""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from jointdep_core.world import load_world

from jointdep_sim.errors import SimulationError
from jointdep_sim.profile import CSV_HEADER
from jointdep_sim.simulation import Simulation
from jointdep_sim.trajectory import Ramp


@pytest.fixture
def cabinet() -> Iterator[Simulation]:
    with Simulation(load_world('pr2_cabinet'), seed=2) as sim:
        yield sim


def test_a_move_retries_a_locked_joint_after_its_master_moved(cabinet: Simulation) -> None:
    result = cabinet.move({'drawer': 0.2, 'key': 1.45})
    assert result.reached, result.message
    assert result.configuration['drawer'] == pytest.approx(0.2, abs=1e-3)
    assert result.configuration['key'] == pytest.approx(1.45, abs=math.radians(0.5))


def test_a_move_that_cannot_succeed_reports_the_blocked_joint(cabinet: Simulation) -> None:
    result = cabinet.move({'drawer': 0.2, 'key': 2.5})
    assert not result.reached
    assert result.message.startswith('drawer is blocked')
    assert result.configuration['key'] == pytest.approx(2.5, abs=math.radians(0.5))


def test_a_joint_already_at_its_target_is_reached_without_time(cabinet: Simulation) -> None:
    result = cabinet.move({'key': 0.0})
    assert result.reached and cabinet.time == 0.0


def test_cancel_stops_the_joint_where_it_is(cabinet: Simulation) -> None:
    cabinet.begin_move({'key': 3.0})
    cabinet.step(500)
    cabinet.cancel_move('stop now')
    assert not cabinet.moving
    assert cabinet.result is not None and not cabinet.result.reached and cabinet.result.message == 'stop now'
    stopped = cabinet.configuration()['key']
    assert 0.3 < stopped < 1.0
    cabinet.step(500)
    assert cabinet.configuration()['key'] == pytest.approx(stopped, abs=1e-6)


def test_time_advances_by_the_steps_and_an_idle_wrench_is_bias_plus_noise() -> None:
    sim = Simulation(load_world('pr2_cabinet'), force_noise=0.1, torque_noise=0.0,
                     force_bias=(1.0, 2.0, 3.0), torque_bias=(0.0, 0.0, 0.5))
    samples = sim.step(4000)
    assert sim.time == pytest.approx(4.0)
    np.testing.assert_allclose(samples.t, np.arange(1, 4001) * 1e-3)
    np.testing.assert_allclose(samples.force.mean(axis=0), [1.0, 2.0, 3.0], atol=0.01)
    np.testing.assert_allclose(samples.force.std(axis=0), [0.1, 0.1, 0.1], rtol=0.05)
    np.testing.assert_allclose(samples.torque, np.tile([0.0, 0.0, 0.5], (4000, 1)))
    force, torque = sim.wrench()
    np.testing.assert_allclose(force, samples.force[-1])
    np.testing.assert_allclose(torque, samples.torque[-1])


def test_same_seed_same_profile_other_seed_other_noise() -> None:
    world = load_world('pr2_cabinet')
    first = Simulation(world, seed=7).sweep('key')
    again = Simulation(world, seed=7).sweep('key')
    other = Simulation(world, seed=8).sweep('key')
    for name in ('t', 'position', 'velocity', 'force'):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    np.testing.assert_array_equal(first.position, other.position)
    assert not np.array_equal(first.force, other.force)


def test_reset_returns_to_the_start_with_the_new_seed(cabinet: Simulation) -> None:
    cabinet.move({'key': 1.45})
    cabinet.reset(3, {'key': 2.0})
    assert cabinet.time == 0.0 and cabinet.configuration() == {'drawer': 0.0, 'key': 2.0}
    assert cabinet.locked('drawer')


def test_sweep_covers_the_range_there_and_back_and_writes_the_csv(cabinet: Simulation, tmp_path: Path) -> None:
    profile = cabinet.sweep('key')
    assert profile.reached and profile.joint == 'key'
    assert profile.position.max() == pytest.approx(math.pi, abs=math.radians(0.5))
    assert profile.position[-1] == pytest.approx(0.0, abs=math.radians(0.5))
    assert np.all(np.diff(profile.t) > 0)
    path = profile.to_csv(tmp_path / 'key.csv')
    lines = path.read_text(encoding='utf-8').splitlines()
    assert lines[0] == CSV_HEADER and len(lines) == len(profile) + 1
    table = np.loadtxt(path, delimiter=',', skiprows=1)
    np.testing.assert_allclose(table, np.column_stack([profile.t, profile.position, profile.velocity,
                                                       profile.force]), rtol=1e-8, atol=1e-12)


def test_a_locked_joint_sweep_is_not_reached_and_does_not_move(cabinet: Simulation) -> None:
    profile = cabinet.sweep('drawer')
    assert not profile.reached
    assert np.abs(profile.position).max() <= 1e-3


def test_a_full_key_turn_takes_a_few_simulated_seconds(cabinet: Simulation) -> None:
    cabinet.move({'key': math.pi})
    assert 1.0 <= cabinet.time <= 3.0


def test_ramp_reaches_its_goal_with_bounded_speed_and_acceleration() -> None:
    ramp = Ramp(1.0, -0.5, 2.0, 10.0)
    times = np.linspace(0.0, ramp.duration, 2001)
    states = np.array([ramp.at(float(t)) for t in times])
    assert states[0, 0] == 1.0 and states[-1, 0] == -0.5
    assert np.abs(states[:, 1]).max() <= 2.0 + 1e-12
    np.testing.assert_allclose(np.gradient(states[:, 0], times), states[:, 1], atol=0.02)
    short = Ramp(0.0, 0.1, 2.0, 10.0)
    assert short.cruise == pytest.approx(1.0) and short.duration == pytest.approx(0.2)


@pytest.mark.parametrize(('targets', 'match'), [
    ({'lid': 0.1}, "unknown joint 'lid'; known joints: drawer, key"),
    ({'drawer': 0.5}, r'drawer: target 0.5 is outside its limits \[0, 0.35\]'),
    ({'key': math.nan}, 'key: target nan is outside its limits'),
])
def test_bad_targets_are_errors_naming_the_joint(cabinet: Simulation, targets: dict[str, float],
                                                 match: str) -> None:
    with pytest.raises(SimulationError, match=match):
        cabinet.move(targets)
    assert not cabinet.moving


def test_bad_calls_and_settings_are_errors_naming_them(cabinet: Simulation) -> None:
    with pytest.raises(SimulationError, match='max_velocity: need a finite value > 0'):
        cabinet.move({'key': 1.0}, max_velocity=-1.0)
    with pytest.raises(SimulationError, match='step: n must be an integer >= 0'):
        cabinet.step(-1)
    with pytest.raises(SimulationError, match="unknown joint 'lid'"):
        cabinet.locked('lid')
    with pytest.raises(SimulationError, match="unknown joint 'lid'"):
        cabinet.sweep('lid')
    cabinet.begin_move({'key': 1.0})
    with pytest.raises(SimulationError, match='a motion is already underway'):
        cabinet.begin_move({'key': 2.0})
    world = load_world('pr2_cabinet')
    with pytest.raises(SimulationError, match='time_step: need a finite value > 0'):
        Simulation(world, time_step=0.0)
    with pytest.raises(SimulationError, match='time_step: 0.05 s is too coarse'):
        Simulation(world, time_step=0.05)
    with pytest.raises(SimulationError, match='force_noise: need a finite value >= 0'):
        Simulation(world, force_noise=-0.1)
    with pytest.raises(SimulationError, match='torque_bias: need three finite numbers'):
        Simulation(world, torque_bias=(1.0, 2.0))
    with pytest.raises(SimulationError, match=r'configuration: drawer: target 1.0 is outside its limits'):
        Simulation(world, configuration={'drawer': 1.0})
