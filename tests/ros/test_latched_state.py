"""The latest state is latched (keep-last 1) with a revision: a late joiner gets belief_node's belief, cpd_node's
borders of every joint and maxce_node's progress at once, as one message, and a restarted node goes on above the
revisions it published before."""

from __future__ import annotations

import signal
from pathlib import Path
from typing import Any

import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState

from jointdep_core.observations import Observation
from jointdep_msgs.msg import DependencyBelief, ExplorationProgress, LockingObservation, SegmentBorders
from jointdep_node.names import BELIEF_LATEST, JOINT_STATES, OBSERVATIONS, PROGRESS, SEGMENTS_LATEST
from jointdep_node.processes import find_executable
from jointdep_node.qos import observation_qos, state_qos
from jointdep_ros.conversions import observation_to_msg
from support import RosProbe, wait_until
from waits import DEFAULT_TIMEOUT, publish_until

BELIEF_NODE = str(find_executable('jointdep_ros', 'belief_node'))
CPD = str(find_executable('jointdep_ros', 'cpd_node'))
MAXCE = str(find_executable('jointdep_ros', 'maxce_node'))
SENT = [Observation(0, 'drawer', False, {'drawer': 0.0, 'key': 1.45}, 'sim'),
        Observation(1, 'drawer', True, {'drawer': 0.0, 'key': 3.0}, 'sim'),
        Observation(2, 'key', False, {'drawer': 0.0, 'key': 3.0}, 'sim')]


def _late_joiner(namespace: str, kind: type, topic: str) -> list[Any]:
    """What a node that joins now receives first on a latest-state topic (no service call, no other topic)."""
    received: list[Any] = []
    with RosProbe('late_joiner', namespace) as late:
        late.node.create_subscription(kind, topic, received.append, state_qos())
        assert late.spin_until(lambda: bool(received), DEFAULT_TIMEOUT), f'nothing on {topic}'
    return received


def _motions(borders: SegmentBorders) -> dict[str, int]:
    return {m.joint: int(m.motions) for m in borders.joints}


@pytest.mark.restarts
def test_a_late_joiner_gets_the_latest_belief_at_once_and_a_restart_does_not_go_back(
        processes, ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    log = tmp_path / 'obs.jsonl'
    start = [BELIEF_NODE, '--ros-args', '-p', f'log:={log}', '-p', 'use_changepoints:=false']
    first = processes.start(start, name='belief_node')
    followed: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, BELIEF_LATEST, followed.append, state_qos())
    publisher = ros_probe.node.create_publisher(LockingObservation, OBSERVATIONS, observation_qos())
    for count, observation in enumerate(SENT, start=1):
        publish_until(ros_probe, lambda o=observation: publisher.publish(observation_to_msg(o)),
                      lambda c=count: followed and followed[-1].observations == c)
    latest = followed[-1]
    assert [b.revision for b in followed] == sorted({b.revision for b in followed})

    joined = _late_joiner(ros_namespace, DependencyBelief, BELIEF_LATEST)
    assert [(b.revision, b.observations) for b in joined] == [(latest.revision, len(SENT))]

    first.send_signal(signal.SIGKILL)            # a crash: nothing is written on the way out
    assert wait_until(lambda: first.poll() is not None, 10.0)
    processes.start(start, name='belief_node')
    assert ros_probe.spin_until(lambda: followed[-1].revision != latest.revision, DEFAULT_TIMEOUT)
    restarted = _late_joiner(ros_namespace, DependencyBelief, BELIEF_LATEST)
    assert len(restarted) == 1 and restarted[0].observations == len(SENT)
    assert restarted[0].revision > latest.revision


@pytest.mark.restarts
def test_a_late_joiner_gets_every_joints_latest_borders_at_once_and_a_restart_does_not_go_back(
        processes, ros_probe: RosProbe, ros_namespace: str, tmp_path: Path) -> None:
    journal = tmp_path / 'motions.jsonl'
    start = [CPD, '--ros-args', '-p', 'force_mode:=effort', '-p', f'journal:={journal}']
    first = processes.start(start, name='cpd_node')
    followed: list[SegmentBorders] = []
    ros_probe.node.create_subscription(SegmentBorders, SEGMENTS_LATEST, followed.append, state_qos())
    states = ros_probe.node.create_publisher(JointState, JOINT_STATES, QoSProfile(depth=1000))
    assert ros_probe.spin_until(lambda: states.get_subscription_count() > 0, DEFAULT_TIMEOUT), processes.output(first)

    def publish(t: float, key: float) -> None:
        msg = JointState(name=['drawer', 'key'], position=[0.0, key], velocity=[0.0, 0.0], effort=[0.0, 0.0])
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))
        states.publish(msg)

    for k in range(50):                       # heard: the first borders of both joints
        publish(100.0 + 0.01 * k, 0.5)
    assert ros_probe.spin_until(lambda: bool(followed), DEFAULT_TIMEOUT), processes.output(first)
    for k in range(50):                       # a new stream with the key elsewhere: a motion counted as lost
        publish(40.0 + 0.01 * k, 1.8)
    assert ros_probe.spin_until(lambda: _motions(followed[-1]).get('key') == 1, DEFAULT_TIMEOUT), \
        processes.output(first)
    latest = followed[-1]
    assert [b.revision for b in followed] == sorted({b.revision for b in followed})

    joined = _late_joiner(ros_namespace, SegmentBorders, SEGMENTS_LATEST)
    assert [b.revision for b in joined] == [latest.revision]
    assert _motions(joined[0]) == {'drawer': 0, 'key': 1}

    first.send_signal(signal.SIGKILL)
    assert wait_until(lambda: first.poll() is not None, 10.0)
    processes.start(start, name='cpd_node')
    stamps = iter(range(10 ** 6))
    # joint states are volatile and the killed node's subscription lingers: publish until the new node heard one
    publish_until(ros_probe, lambda: publish(50.0 + 0.01 * next(stamps), 1.8),
                  lambda: followed[-1].revision != latest.revision)
    again = _late_joiner(ros_namespace, SegmentBorders, SEGMENTS_LATEST)
    assert len(again) == 1 and again[0].revision > latest.revision
    assert again[0].revision == followed[-1].revision and _motions(again[0]) == _motions(followed[-1])


@pytest.mark.restarts
def test_a_late_joiner_gets_the_explorers_progress_at_once_and_a_restart_does_not_go_back(
        processes, ros_namespace: str) -> None:
    start = [MAXCE, '--ros-args', '-p', 'server_wait:=600.0', '-p', 'max_actions:=7', '-p', 'exploration:=e1']
    first = processes.start(start, name='maxce_node')     # no graph: it stays at its start
    joined = _late_joiner(ros_namespace, ExplorationProgress, PROGRESS)
    assert [(p.phase, p.step, p.steps, p.exploration, p.explorer) for p in joined] == \
        [(ExplorationProgress.STARTING, 0, 7, 'e1', f'{ros_namespace}/maxce_node')], processes.output(first)
    first.send_signal(signal.SIGKILL)
    assert wait_until(lambda: first.poll() is not None, 10.0)
    processes.start(start, name='maxce_node')
    again = _late_joiner(ros_namespace, ExplorationProgress, PROGRESS)
    assert len(again) == 1 and again[0].revision > joined[0].revision
