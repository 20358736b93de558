"""A node's readiness is a ROS fact: latched on its private ~/ready, what it waits for until it is ready.

Real node processes over DDS; every wait is for the state the node publishes, never for a log line.
"""

from __future__ import annotations

import subprocess

import pytest
from sensor_msgs.msg import JointState

from jointdep_msgs.srv import QueryLockingState
from jointdep_node.names import JOINT_STATES, ORACLE
from jointdep_node.processes import find_executable
from jointdep_node.readiness import NOT_HEARD, ReadinessWatch, wait_ready
from waits import DEFAULT_TIMEOUT, publish_until

ORACLE_NODE = str(find_executable('jointdep_ros', 'oracle_node'))


def _human_oracle(processes) -> subprocess.Popen[bytes]:
    """An oracle_node with the human backend: it waits for joint states before it can ask anything."""
    return processes.start([ORACLE_NODE, '--ros-args', '-p', 'backend:=human'], name='oracle_node',
                           stdin=subprocess.PIPE)


def test_a_late_subscriber_gets_the_latched_readiness_at_once(processes, ros_probe, ros_namespace) -> None:
    processes.start([ORACLE_NODE, '--ros-args', '-p', 'backend:=sim'], name='oracle_node')
    # its service is up: the readiness, published before it, went out before anyone subscribed
    client = ros_probe.node.create_client(QueryLockingState, ORACLE)
    assert client.wait_for_service(timeout_sec=DEFAULT_TIMEOUT)
    ready = wait_ready(ros_probe, ['oracle_node'], DEFAULT_TIMEOUT)['oracle_node']
    assert ready.node == f'{ros_namespace}/oracle_node'
    assert ready.ready and list(ready.waiting_for) == []


def test_a_node_says_what_it_waits_for_and_is_ready_once_that_holds(processes, ros_probe, ros_namespace) -> None:
    _human_oracle(processes)
    watch = ReadinessWatch(ros_probe.node, ['oracle_node'])
    assert ros_probe.spin_until(lambda: watch.latest['oracle_node'] is not None, DEFAULT_TIMEOUT)
    assert watch.waiting() == {'oracle_node': [f'joint states on {ros_namespace}/{JOINT_STATES}']}
    states = ros_probe.node.create_publisher(JointState, JOINT_STATES, 10)
    publish_until(ros_probe, lambda: states.publish(JointState(name=['drawer', 'key'], position=[0.1, 1.5])),
                  lambda: watch.ready)
    latest = watch.latest['oracle_node']
    assert latest is not None and latest.ready and list(latest.waiting_for) == []
    assert watch.waiting() == {}


def test_waiting_for_nodes_not_ready_names_each_and_what_it_waits_for(processes, ros_probe, ros_namespace) -> None:
    _human_oracle(processes)
    watch = ReadinessWatch(ros_probe.node, ['oracle_node'])
    assert ros_probe.spin_until(lambda: watch.latest['oracle_node'] is not None, DEFAULT_TIMEOUT)
    expected = (f'not ready within 10 s:\noracle_node: joint states on {ros_namespace}/{JOINT_STATES}\n'
                f'nobody: {NOT_HEARD}')
    with pytest.raises(TimeoutError, match=f'^{expected.replace("(", "[(]").replace(")", "[)]")}$'):
        wait_ready(ros_probe, ['oracle_node', 'nobody'], 10.0)


def test_maxce_node_tells_a_silent_publisher_of_its_joint_states_from_a_missing_one(
        processes, ros_probe, ros_namespace) -> None:
    maxce = str(find_executable('jointdep_ros', 'maxce_node'))
    processes.start([maxce, '--ros-args', '-p', 'server_wait:=600.0'], name='maxce_node')
    watch = ReadinessWatch(ros_probe.node, ['maxce_node'])
    topic = f'{ros_namespace}/{JOINT_STATES}'

    def states() -> list[str]:
        return [w for w in watch.waiting().get('maxce_node', []) if w.startswith('joint states of')]

    assert ros_probe.spin_until(lambda: states() == [f'joint states of drawer, key (no publisher of {topic})'],
                                DEFAULT_TIMEOUT), watch.waiting()
    ros_probe.node.create_publisher(JointState, JOINT_STATES, 10)      # discovered, and never publishes
    assert ros_probe.spin_until(
        lambda: states() == [f'joint states of drawer, key (1 publisher of {topic}, nothing heard yet)'],
        DEFAULT_TIMEOUT), watch.waiting()
