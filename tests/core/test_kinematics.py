"""Kinematics without a simulator: the furniture chain, the PR2's forward and inverse kinematics, watching motions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from jointdep_core.kinematics import (
    LIMIT_TOLERANCE, PR2_RIGHT_ARM, ArmPlanner, ArmStatus, ArmTrajectory, FurnitureChain, KinematicsError, MotionWatch,
    Proprioception, RobotModel, grasp_rotation,
)
from jointdep_core.world import load_world
from jointdep_sim.pr2_description import robot_description

# an arm posture that holds pr2_cabinet's key when the base stands as jointdep_sim places it
SEED = dict(zip(PR2_RIGHT_ARM, (0.0, 0.3, -1.57, -1.5, 1.57, -0.3, 0.0)))


@pytest.fixture(scope='module')
def pr2() -> RobotModel:
    return RobotModel(robot_description())


def test_the_chain_carries_the_key_on_the_drawer_and_solves_back_its_positions() -> None:
    chain = FurnitureChain(load_world('pr2_cabinet'))
    assert chain.names == ('drawer', 'key') and chain.revolute == (False, True)
    rotation, origin = chain.pose({})
    np.testing.assert_allclose(origin, (0.62, 0.0, 0.80))
    np.testing.assert_allclose(rotation, np.eye(3), atol=1e-12)
    rotation, origin = chain.pose({'drawer': 0.2, 'key': 1.0})
    np.testing.assert_allclose(origin, (0.42, 0.0, 0.80), atol=1e-12)      # the drawer pulls along -x
    np.testing.assert_allclose(rotation[:, 2], (0.0, math.sin(1.0), math.cos(1.0)), atol=1e-12)  # about -x
    solved, residual = chain.solve((rotation, origin), {'drawer': 0.1, 'key': 0.5})
    assert residual < 1e-9
    assert solved == pytest.approx({'drawer': 0.2, 'key': 1.0}, abs=1e-9)


def test_chain_efforts_are_the_force_along_the_drawer_and_the_torque_about_the_key() -> None:
    chain = FurnitureChain(load_world('pr2_cabinet'))
    efforts = chain.efforts({'key': 0.7}, np.array([-5.0, 1.0, 2.0]), np.array([-0.3, 0.2, 0.1]))
    assert efforts == pytest.approx({'drawer': 5.0, 'key': 0.3})


def test_grasp_rotation_is_approach_then_up_cross_approach_then_up() -> None:
    grasp = load_world('pr2_cabinet').grasp
    assert grasp is not None
    np.testing.assert_allclose(grasp_rotation(grasp), np.eye(3))


def test_pr2_forward_kinematics_knows_the_joints_and_the_hand(pr2: RobotModel) -> None:
    assert {'torso_lift_joint', *PR2_RIGHT_ARM} <= set(pr2.joint_names)
    rotation, origin = pr2.relative({}, 'r_gripper_tool_frame', 'r_wrist_roll_link')
    np.testing.assert_allclose(origin, (0.18, 0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(rotation, np.eye(3), atol=1e-12)
    mass, centre = pr2.subtree_mass({}, 'r_wrist_roll_joint')
    assert mass == pytest.approx(1.46, abs=0.01)
    wrist = pr2.pose({}, 'r_wrist_roll_link')[1]
    assert 0.05 < centre[0] - wrist[0] < 0.12                          # ahead of the wrist, in the gripper
    # a continuous joint turns through a full circle and comes back unwrapped next to the hint
    far = pr2.positions(pr2.configuration({'r_wrist_roll_joint': 7.0}), ['r_wrist_roll_joint'],
                        near={'r_wrist_roll_joint': 6.5})
    assert far['r_wrist_roll_joint'] == pytest.approx(7.0)


def test_inverse_kinematics_reaches_a_pose_inside_the_limits(pr2: RobotModel) -> None:
    start = dict(SEED, torso_lift_joint=0.2)
    rotation, origin = pr2.pose(start, 'r_gripper_tool_frame')
    goal = (rotation, origin + np.array([-0.05, 0.02, 0.03]))
    solution = pr2.inverse(start, 'r_gripper_tool_frame', goal, PR2_RIGHT_ARM)
    reached = pr2.pose({**start, **solution}, 'r_gripper_tool_frame')
    np.testing.assert_allclose(reached[1], goal[1], atol=1e-5)
    np.testing.assert_allclose(reached[0], goal[0], atol=1e-5)
    for name in PR2_RIGHT_ARM:
        lower, upper = pr2.limits(name)
        assert lower - 1e-9 <= solution[name] <= upper + 1e-9
    with pytest.raises(KinematicsError, match='r_gripper_tool_frame cannot reach the pose'):
        pr2.inverse(start, 'r_gripper_tool_frame', (rotation, origin + np.array([2.0, 0.0, 0.0])), PR2_RIGHT_ARM)


def test_bad_robot_descriptions_and_names_are_errors(pr2: RobotModel) -> None:
    with pytest.raises(KinematicsError, match='robot_description: not a URDF'):
        RobotModel('<robot name="x"><link name="a"/><joint name="j" type="revolute"></robot>')
    with pytest.raises(KinematicsError, match="no link or frame 'gripper'"):
        pr2.pose({}, 'gripper')
    with pytest.raises(KinematicsError, match="no movable joint 'hinge'"):
        pr2.limits('hinge')
    data = load_world('pr2_cabinet')
    with pytest.raises(KinematicsError, match='drawer_with_lock: the world file has no grasp entry'):
        FurnitureChain(load_world('drawer_with_lock'))
    with pytest.raises(KinematicsError, match='not calibrated yet'):
        Proprioception(pr2, FurnitureChain(data)).positions({})


def test_a_robot_state_without_a_joint_that_carries_the_hand_is_an_error(pr2: RobotModel) -> None:
    """Pinocchio would put the joint left out at zero: the furniture would seem to move."""
    assert pr2.supporting('r_gripper_tool_frame') == ('torso_lift_joint', *PR2_RIGHT_ARM)
    sense = Proprioception(pr2, FurnitureChain(load_world('pr2_cabinet')))
    assert sense.required == ('torso_lift_joint', *PR2_RIGHT_ARM)
    with pytest.raises(KinematicsError, match=r'1 of the joints that carry .* have no position \(torso_lift_joint\)'):
        sense.calibrate(SEED)
    robot = dict(SEED, torso_lift_joint=0.2, head_pan_joint=0.1)     # other joints may come or not
    sense.calibrate(robot)
    del robot['r_elbow_flex_joint']
    with pytest.raises(KinematicsError, match=r'have no position \(r_elbow_flex_joint\)'):
        sense.feel(robot)


def test_a_joint_that_carries_the_hand_far_outside_its_limits_is_an_error(pr2: RobotModel) -> None:
    """Near its limits a joint is felt as reported (encoders overshoot); beyond the tolerance, or NaN, it is corrupt."""
    sense = Proprioception(pr2, FurnitureChain(load_world('pr2_cabinet')))
    lower, upper = pr2.limits('r_elbow_flex_joint')
    robot = dict(SEED, torso_lift_joint=0.2)
    sense.calibrate(robot)
    for value in (upper + 0.5 * LIMIT_TOLERANCE, lower - 0.5 * LIMIT_TOLERANCE):
        sense.require(dict(robot, r_elbow_flex_joint=value))
    for value in (upper + 2 * LIMIT_TOLERANCE, lower - 1.0, math.nan):
        with pytest.raises(KinematicsError, match=r'r_elbow_flex_joint is at .*, outside its limits \[-2\.\d+, 0\] '
                                                  r'by more than 0\.05'):
            sense.feel(dict(robot, r_elbow_flex_joint=value))
    sense.require(dict(robot, r_wrist_roll_joint=40.0))         # continuous: no limits


def test_a_key_held_on_its_axis_is_turned_by_the_wrist_roll_alone(pr2: RobotModel) -> None:
    sense = Proprioception(pr2, FurnitureChain(load_world('pr2_cabinet')))
    robot = dict(SEED, torso_lift_joint=0.2)
    sense.calibrate(robot)
    planner = ArmPlanner(sense)
    turn = planner.plan(robot, {'drawer': 0.0, 'key': 0.0}, {'key': 1.0}, linear_velocity=0.1, angular_velocity=1.0)
    assert turn.roll_only and turn.duration == pytest.approx(1.5)
    moved = np.abs(turn.positions[-1] - turn.positions[0]) > 1e-12
    assert moved.tolist() == [name == 'r_wrist_roll_joint' for name in PR2_RIGHT_ARM]
    end = {**robot, **dict(zip(PR2_RIGHT_ARM, turn.positions[-1]))}
    assert sense.positions(end)[0] == pytest.approx({'drawer': 0.0, 'key': 1.0}, abs=1e-9)
    pull = planner.plan(robot, {'drawer': 0.0, 'key': 0.0}, {'drawer': 0.1}, linear_velocity=0.1,
                        angular_velocity=1.0)
    assert not pull.roll_only
    for row in [*pull.positions[::10], pull.positions[-1]]:
        felt = sense.positions({**robot, **dict(zip(PR2_RIGHT_ARM, row))})[0]
        assert felt['key'] == pytest.approx(0.0, abs=1e-5)          # a straight pull along the drawer's axis
    assert felt['drawer'] == pytest.approx(0.1, abs=1e-5)
    with pytest.raises(KinematicsError, match=r'drawer: target 0\.5 is outside its limits \[0, 0\.35\]'):
        planner.plan(robot, {'drawer': 0.0, 'key': 0.0}, {'drawer': 0.5}, linear_velocity=0.1, angular_velocity=1.0)


@pytest.mark.parametrize('tilt', [5e-6, 1e-3, 4e-3])
def test_a_key_a_little_off_the_roll_axis_is_still_turned_by_the_roll_and_the_offset_rides_along(
        pr2: RobotModel, tilt: float) -> None:
    sense = Proprioception(pr2, FurnitureChain(load_world('pr2_cabinet')))
    robot = dict(SEED, torso_lift_joint=0.2)
    sense.calibrate(robot)
    bent = dict(robot, r_wrist_flex_joint=robot['r_wrist_flex_joint'] + tilt)    # the tool tilted off the key axis
    felt, residual = sense.positions(bent)
    assert residual == pytest.approx(tilt, rel=0.05)
    turn = ArmPlanner(sense).plan(bent, felt, {'key': felt['key'] + 1.0}, linear_velocity=0.1, angular_velocity=1.0)
    assert turn.roll_only
    moved = dict(zip(PR2_RIGHT_ARM, turn.positions[-1] - turn.positions[0]))
    assert moved.pop('r_wrist_roll_joint') == pytest.approx(-1.0, abs=3.0 * tilt)
    assert max(abs(value) for value in moved.values()) < 3.0 * tilt     # rad: only the misalignment is corrected
    for row in turn.positions:
        along = sense.positions({**bent, **dict(zip(PR2_RIGHT_ARM, row))})
        assert along[0]['drawer'] == pytest.approx(felt['drawer'], abs=1e-9)    # m: the key turns in place
        assert along[1] == pytest.approx(residual, rel=1e-3)                    # the tilt is kept, not pushed out
    assert along[0]['key'] == pytest.approx(felt['key'] + 1.0, abs=1e-9)


def test_a_key_far_off_the_roll_axis_is_turned_by_the_whole_arm(pr2: RobotModel) -> None:
    sense = Proprioception(pr2, FurnitureChain(load_world('pr2_cabinet')))
    robot = dict(SEED, torso_lift_joint=0.2)
    sense.calibrate(robot)
    bent = dict(robot, r_wrist_flex_joint=robot['r_wrist_flex_joint'] + 0.02)
    felt, _ = sense.positions(bent)
    turn = ArmPlanner(sense).plan(bent, felt, {'key': 1.0}, linear_velocity=0.1, angular_velocity=1.0)
    assert not turn.roll_only
    end = sense.positions({**bent, **dict(zip(PR2_RIGHT_ARM, turn.positions[-1]))})[0]
    assert end == pytest.approx({'drawer': felt['drawer'], 'key': 1.0}, abs=1e-9)


def _trajectory(start: dict[str, float], goal: dict[str, float]) -> ArmTrajectory:
    return ArmTrajectory(PR2_RIGHT_ARM, np.array([0.0, 1.0]), np.zeros((2, 7)), (start, goal), False)


def test_motion_watch_tells_reached_blocked_and_stopped_short() -> None:
    revolute = {'drawer': False, 'key': True}
    start, goal = {'drawer': 0.0, 'key': 1.4}, {'drawer': 0.2, 'key': 1.4}
    watch = MotionWatch(_trajectory(start, goal), revolute=revolute, force_limit=40.0, torque_limit=4.0)
    assert watch.update(0.5, {'drawer': 0.1, 'key': 1.4}, {'drawer': 5.0}) is ArmStatus.MOVING
    assert watch.update(1.0, {'drawer': 0.1995, 'key': 1.4}, {'drawer': 5.0}) is ArmStatus.REACHED
    watch = MotionWatch(_trajectory(start, goal), revolute=revolute, force_limit=40.0, torque_limit=4.0)
    assert watch.update(0.10, {'drawer': 0.0, 'key': 1.4}, {'drawer': 45.0}) is ArmStatus.MOVING   # a spike
    assert watch.update(0.11, {'drawer': 0.0, 'key': 1.4}, {'drawer': 20.0}) is ArmStatus.MOVING
    assert watch.update(0.12, {'drawer': 0.0, 'key': 1.4}, {'drawer': 45.0}) is ArmStatus.MOVING
    assert watch.update(0.15, {'drawer': 0.0, 'key': 1.4}, {'drawer': -41.0}) is ArmStatus.BLOCKED
    assert watch.message.startswith('drawer is blocked at 0 (target 0.2): effort -41 beyond the limit 40')
    watch = MotionWatch(_trajectory(start, goal), revolute=revolute, force_limit=40.0, torque_limit=4.0)
    assert watch.update(1.2, {'drawer': 0.15, 'key': 1.4}, {'drawer': 30.0}) is ArmStatus.MOVING
    assert watch.update(1.6, {'drawer': 0.15, 'key': 1.4}, {'drawer': 30.0}) is ArmStatus.MOVING
    assert watch.update(1.7, {'drawer': 0.15, 'key': 1.4}, {'drawer': 30.0}) is ArmStatus.BLOCKED
    assert 'drawer stopped at 0.15, not within 0.001 of its target 0.2' in watch.message
    # an arm that started late is still moving after the planned end: not over yet
    watch = MotionWatch(_trajectory(start, goal), revolute=revolute, force_limit=40.0, torque_limit=4.0)
    for step in range(30):
        t = 1.0 + 0.1 * step
        assert watch.update(t, {'drawer': 0.005 * step, 'key': 1.4}, {'drawer': 5.0}) is ArmStatus.MOVING
    assert watch.update(4.0, {'drawer': 0.2, 'key': 1.4}, {'drawer': 5.0}) is ArmStatus.REACHED
