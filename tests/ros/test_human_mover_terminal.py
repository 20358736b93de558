"""human_mover: tells the person where to move, waits for Enter, returns the configuration from /joint_states."""

from __future__ import annotations

import subprocess

import pytest
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_ros.cli.run import find_executable

MOVER = str(find_executable('jointdep_ros', 'human_mover'))


def _setup(processes, ros_probe):
    proc = processes.start([MOVER], name='human_mover', stdin=subprocess.PIPE)
    states = ros_probe.node.create_publisher(JointState, '/joint_states', 10)
    client = ActionClient(ros_probe.node, MoveJoints, '/human_mover/move_joints')
    assert client.wait_for_server(timeout_sec=30.0), processes.output(proc)
    assert ros_probe.spin_until(lambda: states.get_subscription_count() > 0, 10.0)
    return proc, states, client


def _say(proc, text: str) -> None:
    proc.stdin.write(text.encode())
    proc.stdin.flush()


def test_human_mover_returns_the_configuration_the_person_reached(processes, ros_probe) -> None:
    proc, states, client = _setup(processes, ros_probe)
    states.publish(JointState(name=['drawer', 'key'], position=[0.0, 0.0]))
    ros_probe.spin_until(lambda: False, 0.3)
    handle = ros_probe.wait_future(client.send_goal_async(MoveJoints.Goal(names=['key'], positions=[1.4])), 10.0)
    assert handle.accepted
    result_future = handle.get_result_async()
    assert ros_probe.spin_until(lambda: "move 'key' to 1.4000 (now 0.0000)" in processes.output(proc), 10.0)
    _say(proc, 'what?\n')
    assert ros_probe.spin_until(lambda: 'please press Enter' in processes.output(proc), 10.0)
    states.publish(JointState(name=['drawer', 'key'], position=[0.0, 1.41]))
    ros_probe.spin_until(lambda: False, 0.3)
    _say(proc, '\n')
    result = ros_probe.wait_future(result_future, 10.0).result
    assert result.reached
    assert list(result.achieved) == pytest.approx([1.41])


def test_human_mover_reports_not_reached_when_the_joint_did_not_move(processes, ros_probe) -> None:
    proc, states, client = _setup(processes, ros_probe)
    states.publish(JointState(name=['drawer', 'key'], position=[0.0, 0.0]))
    ros_probe.spin_until(lambda: False, 0.3)
    handle = ros_probe.wait_future(client.send_goal_async(MoveJoints.Goal(names=['drawer'], positions=[0.3])), 10.0)
    result_future = handle.get_result_async()
    assert ros_probe.spin_until(lambda: "move 'drawer' to 0.3000" in processes.output(proc), 10.0)
    _say(proc, 'fail\n')
    result = ros_probe.wait_future(result_future, 10.0).result
    assert not result.reached
    assert list(result.achieved) == pytest.approx([0.0])
    assert 'drawer not within 0.02 of the target (the person reported it does not move)' == result.message


def test_human_mover_aborts_on_eof(processes, ros_probe) -> None:
    proc, states, client = _setup(processes, ros_probe)
    handle = ros_probe.wait_future(client.send_goal_async(MoveJoints.Goal(names=['drawer'], positions=[0.3])), 10.0)
    result_future = handle.get_result_async()
    assert ros_probe.spin_until(lambda: "move 'drawer' to 0.3000" in processes.output(proc), 10.0)
    proc.stdin.close()
    result = ros_probe.wait_future(result_future, 10.0).result
    assert not result.reached
    assert result.message == 'no confirmation: the terminal was closed (EOF)'
