"""The whole-PR2 nodes survive bad input too: proprioception_node and arm_mover drop what they cannot use.

Each bad message is published until the node's warning about it (naming the topic and the field)
appears; then the node must still be running and must not have taken any part of it: no furniture
state comes out of a bad robot state, arm_mover does not become ready on bad input alone. One stray
stamp must not hold proprioception_node's pairing of joint states and F/T samples back, and after
the robot's clock jumps back (a restart) the felt efforts come from the new F/T samples again.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from bad_messages import BAD_JOINT_STATES, BAD_WRENCHES, TIMEOUT, LogWatch, set_stamp, state_msg, wrench_msg
from jointdep_node.processes import find_executable
from jointdep_node.qos import JOINT_STATE_DEPTH, sensor_qos
from jointdep_node.readiness import ReadinessWatch
from pr2_robot import URDF, Robot, good_robot
from waits import publish_until

PROPRIOCEPTION = str(find_executable('jointdep_ros', 'proprioception_node'))
ARM_MOVER = str(find_executable('jointdep_ros', 'arm_mover'))

# Bad furniture states that a robot state passes validation with (no names are known for the robot's
# joints), and that proprioception then finds unusable: they lack the joints that carry the hand.
UNUSABLE = {'only unknown names', 'outside the limits'}
CARRIERS = r'rejected: 8 of the joints that carry r_gripper_tool_frame and r_wrist_roll_link'
JUMPED = r'header\.stamp jumped to 5\.\d+ s: starting a new stream'


def _stamp(msg: JointState) -> float:
    return round(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec, 6)


def _robot_rejections() -> list[tuple[str, JointState, str]]:
    """(label, message, warning pattern) of every bad robot joint state, and an elbow bent 1 rad past its limit."""
    cases = []
    for label, msg, text in BAD_JOINT_STATES:
        cases.append((label, msg, CARRIERS if label in UNUSABLE else 'rejected: ' + re.escape(text)))
    bent = dict(good_robot(), r_elbow_flex_joint=1.0)
    cases.append(('carrier outside its limits', state_msg(list(bent), list(bent.values())),
                  r'rejected: r_elbow_flex_joint is at 1, outside its limits \[-2\.\d+, 0\] '
                  r'by more than 0\.05'))
    return cases


def _stray_stamps(log: LogWatch, publish_at: Any, last: float, topic: str) -> None:
    """A sample stamped 1e6 s ahead and one 1 s back, each published until its warning names it."""
    for stamp, pattern in ((last + 1e6, r'is \d+\.\d+ s after the last sample .* more than the horizon'),
                           (last - 1.0, r'is not after the last sample')):
        log.publish_until(lambda: publish_at(stamp), re.escape(topic) + r': rejected: header\.stamp [\d.]+ ' + pattern)


def test_proprioception_node_drops_bad_states_and_wrenches_and_feels_again_after_a_clock_jump(
        processes, ros_probe) -> None:
    proc = processes.start([PROPRIOCEPTION, '--ros-args', '-p', 'warn_period:=0.001'], name='proprioception_node')
    log = LogWatch(processes, proc, ros_probe)
    robot = Robot(ros_probe)
    felt: list[JointState] = []
    ros_probe.node.create_subscription(JointState, 'furniture/joint_states', felt.append,
                                       sensor_qos(JOINT_STATE_DEPTH))
    robot.description.publish(String(data=URDF))
    log.wait(r'robot description: ')
    assert ros_probe.spin_until(lambda: robot.states.get_subscription_count()
                                and robot.wrenches.get_subscription_count(), TIMEOUT), log.text()
    publish_until(ros_probe, robot.step, lambda: felt)

    for label, msg, pattern in _robot_rejections():
        bad = set_stamp(msg, robot.t + 0.005) if label != 'negative stamp' else msg
        log.publish_until(lambda: robot.states.publish(bad), '/joint_states: ' + pattern)
    _stray_stamps(log, lambda t: robot.states.publish(robot.state(t)), robot.t - 0.01, '/joint_states')
    for _label, msg, text in BAD_WRENCHES:
        bad = set_stamp(msg, robot.t)
        log.publish_until(lambda: robot.wrenches.publish(bad), '/ft/r_gripper_motor: rejected: ' + re.escape(text))
    _stray_stamps(log, lambda t: robot.wrenches.publish(wrench_msg(t)), robot.t - 0.01 + 5e-4,
                  '/ft/r_gripper_motor')

    # the next good state comes out (a state stamped 1e6 s ahead held every later one back before)
    robot.step()
    last = robot.stamps[-1]
    assert ros_probe.spin_until(lambda: any(_stamp(m) == last for m in felt), TIMEOUT), log.text()[-3000:]
    good = set(robot.stamps)
    assert [_stamp(m) for m in felt if _stamp(m) not in good] == []      # nothing from a bad message
    assert all(np.isfinite(m.position).all() and np.isfinite(m.effort).all() for m in felt)
    assert proc.poll() is None
    resting = np.array(felt[-1].effort)

    # the robot restarts: its clock jumps back, and a push on the hand is felt from the new samples
    mark = log.mark()
    robot.t, robot.force, robot.torque = 5.0, (10.0, 10.0, 10.0), (1.0, 1.0, 1.0)

    def pushed() -> bool:
        return any(_stamp(m) < 50.0 and np.abs(np.array(m.effort) - resting).max() > 0.5 for m in felt)

    publish_until(ros_probe, robot.step, pushed)
    log.wait('/joint_states: ' + JUMPED, mark)
    log.wait('/ft/r_gripper_motor: ' + JUMPED, mark)

    # an unreadable robot_description is an error, and the kinematics already built stay in use
    robot.description.publish(String(data='<robot name="broken">'))
    log.wait(r'/robot_description: robot_description unusable: ', mark)
    count = len(felt)
    publish_until(ros_probe, robot.step, lambda: len(felt) > count)
    assert proc.poll() is None


def test_arm_mover_drops_bad_robot_and_furniture_states_and_is_ready_only_on_good_ones(processes, ros_probe) -> None:
    proc = processes.start([ARM_MOVER, '--ros-args', '-p', 'warn_period:=0.001'], name='arm_mover')
    log = LogWatch(processes, proc, ros_probe)
    readiness = ReadinessWatch(ros_probe.node, ['arm_mover'])
    robot = Robot(ros_probe)
    robot.description.publish(String(data=URDF))
    assert ros_probe.spin_until(lambda: robot.states.get_subscription_count()
                                and robot.felt.get_subscription_count(), TIMEOUT), log.text()

    for label, msg, pattern in _robot_rejections():
        bad = set_stamp(msg, robot.t) if label != 'negative stamp' else msg
        log.publish_until(lambda: robot.states.publish(bad), '/joint_states: ' + pattern)
    for label, msg, text in BAD_JOINT_STATES:
        bad = set_stamp(msg, robot.t) if label != 'negative stamp' else msg
        log.publish_until(lambda: robot.felt.publish(bad), '/furniture/joint_states: rejected: ' + re.escape(text))
    assert ros_probe.spin_until(lambda: readiness.latest['arm_mover'] is not None, TIMEOUT)
    waiting = readiness.waiting()['arm_mover']        # not ready: still waiting for good robot and furniture states
    assert [w.split(' on ')[0] for w in waiting if 'joint states' in w] == [
        'robot joint states', 'furniture joint states of drawer, key'], waiting

    def good_pair() -> None:
        robot.step()
        robot.felt.publish(state_msg(['drawer', 'key'], [0.0, 0.0], t=robot.t))

    publish_until(ros_probe, good_pair, lambda: readiness.ready)
    _stray_stamps(log, lambda t: robot.states.publish(robot.state(t)), robot.t - 0.01, '/joint_states')
    _stray_stamps(log, lambda t: robot.felt.publish(state_msg(['drawer', 'key'], [0.0, 0.0], t=t)), robot.t,
                  '/furniture/joint_states')

    mark = log.mark()
    robot.t = 5.0
    publish_until(ros_probe, good_pair, lambda: re.search('/joint_states: ' + JUMPED, log.text(mark)))
    assert proc.poll() is None
