"""The whole PR2 holding pr2_cabinet's key in real pybullet: proprioception against ground truth, the wrist wrench."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from jointdep_core.changepoint import BayesianDetector, detect_motion
from jointdep_core.kinematics import ArmStatus, KinematicsError
from jointdep_core.world import load_world, parse_world, world_to_dict

from jointdep_sim.errors import SimulationError
from jointdep_sim.pr2_description import pr2_urdf_path, robot_description
from jointdep_sim.pr2_mover import Pr2Mover
from jointdep_sim.pr2_robot import ARM_JOINTS, GRAVITY, Pr2World

REPO = Path(__file__).resolve().parents[2]
MILLIMETRE = 1e-3
HALF_DEGREE = math.radians(0.5)
TWO_DEGREES = math.radians(2.0)
LIMIT_ZONE = math.radians(7.0)    # speed ramps at the turning points of a sweep
NO_PATH_TOLERANCE = dict.fromkeys(ARM_JOINTS, 10.0)    # rad: a controller that never aborts a trajectory


@pytest.fixture(scope='module')
def cabinet() -> Pr2World:
    """One PR2 at pr2_cabinet for the read-only checks of this module."""
    sim = Pr2World(load_world('pr2_cabinet'), seed=1)
    sim.step(100)
    yield sim
    sim.close()


def test_the_urdf_comes_from_the_installed_package_with_the_real_joint_names() -> None:
    path = pr2_urdf_path()
    assert path.is_file()
    assert not any(REPO / package in path.parents for package in ('jointdep_core', 'jointdep_sim', 'jointdep_ros'))
    assert not list(REPO.glob('jointdep_*/**/pr2.urdf'))     # used from the installed package, never copied
    assert path.as_posix().endswith('example-robot-data/robots/pr2_description/urdf/pr2.urdf')
    text = robot_description()
    for name in ('torso_lift_joint', *ARM_JOINTS, 'r_gripper_l_finger_joint'):
        assert f'name="{name}"' in text
    assert 'package://example-robot-data/' in text      # as robot_state_publisher publishes it


def test_joint_states_name_every_movable_joint_of_the_urdf(cabinet: Pr2World) -> None:
    positions, velocities, efforts = cabinet.joint_states()
    names = cabinet.joint_names
    assert len(names) == len(positions) == len(velocities) == len(efforts) == 30
    assert {'torso_lift_joint', 'head_pan_joint', 'l_shoulder_pan_joint', *ARM_JOINTS} <= set(names)
    state = dict(zip(names, positions))
    assert 0.0 < state['torso_lift_joint'] <= 0.31
    np.testing.assert_allclose([state[name] for name in ARM_JOINTS], list(cabinet.arm_positions().values()))


def test_the_wrist_wrench_carries_the_hand_weight_and_the_projection_removes_it(cabinet: Pr2World) -> None:
    samples = cabinet.step(500)
    force = samples.force.mean(axis=0)
    assert cabinet.hand_mass == pytest.approx(1.46, abs=0.01)
    assert np.linalg.norm(force) == pytest.approx(cabinet.hand_mass * GRAVITY, rel=0.01)
    mover = Pr2Mover(cabinet)
    efforts = mover.sense.projector(cabinet.robot_positions()).efforts(samples.force, samples.torque).mean(axis=0)
    assert abs(efforts[0]) < 0.02 and abs(efforts[1]) < 0.001     # N, N m: only the noise is left


def test_proprioception_matches_ground_truth_throughout_an_exploration() -> None:
    world = load_world('pr2_cabinet')
    with Pr2World(world, seed=2) as sim:
        mover = Pr2Mover(sim)
        errors: list[tuple[float, float]] = []

        def compare(felt: dict[str, float]) -> None:
            truth = sim.raw_configuration()
            errors.append((abs(felt['drawer'] - truth['drawer']), abs(felt['key'] - truth['key'])))

        plan = [({'drawer': 0.2}, ArmStatus.BLOCKED), ({'key': 1.45}, ArmStatus.REACHED),
                ({'drawer': 0.3}, ArmStatus.REACHED), ({'key': 2.8}, ArmStatus.REACHED),
                ({'drawer': 0.1}, ArmStatus.BLOCKED), ({'key': 1.35}, ArmStatus.REACHED),
                ({'drawer': 0.05, 'key': 1.5}, ArmStatus.REACHED), ({'key': 0.3}, ArmStatus.REACHED)]
        for targets, expected in plan:
            aborts = len(sim.aborts)
            felt = mover.move(targets, observer=compare)
            assert felt.status is expected, (targets, felt.message)
            if expected is ArmStatus.REACHED:           # the path tolerance never stops a free motion
                assert len(sim.aborts) == aborts, (targets, sim.aborts[aborts:])
            for name, value in targets.items():
                if expected is ArmStatus.REACHED:
                    tolerance = 1.5e-3 if name == 'drawer' else math.radians(0.6)   # the watch's, and a bit
                    assert sim.configuration()[name] == pytest.approx(value, abs=tolerance)
        assert len(errors) > 1000
        worst = np.array(errors).max(axis=0)
        assert worst[0] < MILLIMETRE and worst[1] < HALF_DEGREE, worst


def test_proprioception_follows_ground_truth_at_every_update_while_moving() -> None:
    world = load_world('pr2_cabinet')
    with Pr2World(world, seed=3, configuration={'key': 1.45}) as sim:
        mover = Pr2Mover(sim, start={'key': 1.45})
        trajectory = mover.planner.plan(sim.robot_positions(), mover.felt(), {'drawer': 0.33, 'key': 1.3},
                                        linear_velocity=0.15, angular_velocity=1.5)
        sim.follow(trajectory.joints, trajectory.times[1:].tolist(), trajectory.positions[1:].tolist())
        errors = []
        while sim.following:
            sim.step(10)
            felt = mover.felt()
            truth = sim.raw_configuration()
            errors.append((abs(felt['drawer'] - truth['drawer']), abs(felt['key'] - truth['key'])))
        assert sim.configuration()['drawer'] > 0.3
        worst = np.array(errors).max(axis=0)
        assert worst[0] < MILLIMETRE and worst[1] < HALF_DEGREE, worst


def test_a_locked_drawer_pull_is_stopped_by_the_force_limit() -> None:
    with Pr2World(load_world('pr2_cabinet'), seed=4, path_tolerance=NO_PATH_TOLERANCE) as sim:
        mover = Pr2Mover(sim, force_limit=30.0)
        felt = mover.move({'drawer': 0.2})
        assert felt.status is ArmStatus.BLOCKED
        assert 'beyond the limit 30' in felt.message
        assert sim.configuration()['drawer'] < 0.002
        sim.step(300)                                            # the arm holds: it no longer pulls
        assert abs(mover.sense.efforts(sim.robot_positions(), *sim.wrench())['drawer']) < 30.0


def test_a_pull_on_the_locked_drawer_is_aborted_by_the_path_tolerance_in_robot_time() -> None:
    with Pr2World(load_world('pr2_cabinet'), seed=8) as sim:
        mover = Pr2Mover(sim)
        trajectory = mover.planner.plan(sim.robot_positions(), mover.felt(), {'drawer': 0.2},
                                        linear_velocity=0.15, angular_velocity=1.5)
        sim.follow(trajectory.joints, trajectory.times[1:].tolist(), trajectory.positions[1:].tolist())
        begin = sim.time
        felt: list[float] = []
        mover.idle(1.0, lambda t, positions, efforts: felt.append(efforts['drawer']))   # nobody stops the arm
        assert not sim.following
        [abort] = sim.aborts
        assert abort.joint != 'r_wrist_roll_joint' and abs(abort.error) > abort.tolerance == 0.002
        assert abort.t - begin < 0.1                                     # s: within the first 2 mm of the pull
        assert max(abs(f) for f in felt) < 150.0                          # N (about 470 N without the tolerance)
        assert abs(felt[-1]) < 40.0                                       # the arm holds: it no longer pulls
        truth = sim.configuration()
        assert truth['drawer'] < 1e-4 and abs(truth['key']) < math.radians(0.5)


def test_a_release_after_a_long_push_on_the_locked_drawer_leaves_no_tension_in_the_grasp() -> None:
    # a controller that never aborts (ros2_control's on its topic interface): the stop comes late, as over DDS
    with Pr2World(load_world('pr2_cabinet'), seed=7, path_tolerance=NO_PATH_TOLERANCE) as sim:
        mover = Pr2Mover(sim)
        trajectory = mover.planner.plan(sim.robot_positions(), mover.felt(), {'drawer': 0.2},
                                        linear_velocity=0.15, angular_velocity=1.5)
        sim.follow(trajectory.joints, trajectory.times[1:].tolist(), trajectory.positions[1:].tolist())
        sim.step(500)                                   # the stop comes late (as over DDS): the arm pulls on
        pushed = mover.sense.efforts(sim.robot_positions(), *sim.wrench())['drawer']
        mover.release(trajectory.joints)
        felt: list[float] = []
        mover.idle(5.0, lambda t, positions, efforts: felt.append(efforts['drawer']))
        assert pushed > 200.0                           # N: well beyond the force limit
        assert max(abs(f) for f in felt) < 2.0          # N: the hold keeps no push, also after 5 s
        assert mover.move({'key': 1.45}).status is ArmStatus.REACHED
        assert mover.move({'drawer': 0.1}).status is ArmStatus.REACHED


def test_drawer_pull_feels_the_friction_along_its_axis() -> None:
    world = load_world('pr2_cabinet')
    with Pr2World(world, seed=5, configuration={'key': 1.45}) as sim:
        mover = Pr2Mover(sim, start={'key': 1.45})
        felt = mover.move({'drawer': 0.3})
        assert felt.status is ArmStatus.REACHED
        column = felt.names.index('drawer')
        cruise = np.abs(felt.velocity('drawer')) > 0.05
        assert cruise.sum() > 500
        friction = world.joint('drawer').friction
        assert np.median(felt.effort[cruise, column]) == pytest.approx(friction, rel=0.1)


def _assert_at_feedback_ends(where: np.ndarray, going: np.ndarray, ends: np.ndarray, lower: float,
                             upper: float) -> None:
    """Every end has a change point within 2 degrees in both directions; all others lie in the speed ramps."""
    for end in ends:
        for direction in (1.0, -1.0):
            near = np.abs(where - end)[going == direction]
            assert near.size and near.min() <= TWO_DEGREES, (end, direction, np.degrees(where))
    for q in where:
        assert np.abs(ends - q).min() <= TWO_DEGREES or min(q - lower, upper - q) <= LIMIT_ZONE, np.degrees(where)


@pytest.mark.parametrize('seed', [3, 11])
def test_key_sweep_change_points_from_the_projected_wrench_lie_at_the_feedback_ends(seed: int) -> None:
    world = load_world('pr2_cabinet')
    key = world.joint('key')
    ends = np.array([end for band in key.feedback for end in (band.lower, band.upper)])
    with Pr2World(world, seed=seed) as sim:
        up, down = Pr2Mover(sim).sweep('key')
    assert up.status is ArmStatus.REACHED and down.status is ArmStatus.REACHED
    column = up.names.index('key')
    t = np.concatenate([up.t, down.t])
    position = np.concatenate([up.position[:, column], down.position[:, column]])
    velocity = np.concatenate([up.velocity('key'), down.velocity('key')])
    force = np.concatenate([up.effort[:, column], down.effort[:, column]])
    with np.errstate(all='ignore'):
        starts = BayesianDetector(expected_length=500.0).fit(force).predict()
    _assert_at_feedback_ends(position[starts], np.sign(velocity[starts]), ends, key.lower, key.upper)
    changes = detect_motion(t, position, velocity, force, bins=(key.lower, math.radians(1.0)), expected_length=20.0)
    where = changes.position[changes.change_points]
    going = np.sign(np.interp(changes.t[changes.change_points], t, velocity))
    _assert_at_feedback_ends(where, going, ends, key.lower, key.upper)


def test_a_new_trajectory_replaces_the_old_one_and_an_empty_one_holds() -> None:
    with Pr2World(load_world('pr2_cabinet'), seed=6) as sim:
        start = sim.arm_positions()['r_wrist_roll_joint']
        sim.follow(['r_wrist_roll_joint'], [1.0], [[start - 1.0]])
        sim.step(500)
        sim.follow(['r_wrist_roll_joint'], [], [])
        held = sim.arm_positions()['r_wrist_roll_joint']
        sim.step(500)
        assert sim.arm_positions()['r_wrist_roll_joint'] == pytest.approx(held, abs=math.radians(0.5))
        assert -0.9 < held - start < -0.1
        assert sim.configuration()['key'] == pytest.approx(start - held, abs=math.radians(0.5))


def test_bad_requests_name_the_problem() -> None:
    data = world_to_dict(load_world('pr2_cabinet'))
    del data['grasp']
    with pytest.raises(SimulationError, match='pr2_cabinet: robot pr2 needs a grasp entry'):
        Pr2World(parse_world(data))
    with pytest.raises(SimulationError, match="path_tolerance: unknown arm joint 'r_elbow'"):
        Pr2World(load_world('pr2_cabinet'), path_tolerance={'r_elbow': 0.01})
    with pytest.raises(SimulationError, match=r'path_tolerance of r_elbow_flex_joint: need a finite value > 0 rad, '
                                              r'got -0\.01'):
        Pr2World(load_world('pr2_cabinet'), path_tolerance={'r_elbow_flex_joint': -0.01})
    with Pr2World(load_world('pr2_cabinet')) as sim:
        with pytest.raises(SimulationError, match="unknown arm joint 'l_shoulder_pan_joint'"):
            sim.follow(['l_shoulder_pan_joint'], [1.0], [[0.0]])
        with pytest.raises(SimulationError, match='times must increase'):
            sim.follow(['r_wrist_roll_joint'], [1.0, 0.5], [[0.0], [0.1]])
        with pytest.raises(SimulationError, match='step: n must be an integer >= 0'):
            sim.step(-1)
        mover = Pr2Mover(sim)
        with pytest.raises(KinematicsError, match=r'key: target 4\.0 is outside its limits'):
            mover.move({'key': 4.0})
        with pytest.raises(KinematicsError, match="'lid' does not carry the grasped part"):
            mover.move({'lid': 0.1})
