"""Stamps judged against their stream: one sample stamped far ahead is an outlier, not the new clock.

A single joint state stamped +100 s (within cpd_node's 600 s horizon) used to become the stream's
clock: the true samples after it were out of order until three of them started a new stream, and the
motion in progress was counted as lost. Now it is dropped and counted (future_stamp), in cpd_node's
log at exit and in the --json record of `jointdep explore`.
"""

from __future__ import annotations

import copy
import json
import secrets
from pathlib import Path
from typing import Any

from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from jointdep_msgs.msg import JointSegmentation
from jointdep_node.processes import find_executable
from jointdep_node.qos import sensor_qos, state_qos
from jointdep_ros.validation import Rejection, RejectionKind, StampVerdict, StreamClock
from support import ProcessGroup, RosProbe, wait_until

CPD = str(find_executable('jointdep_ros', 'cpd_node'))
HORIZON = 600.0      # cpd_node's default stamp_horizon [s]
STRAY = 100.0        # [s] how far ahead the stray sample is stamped
RUN_LIMIT = 300.0    # [s] a run of 12 actions takes about 20 s


def _kinds(results: list[StampVerdict | Rejection]) -> list[str]:
    return [r.value if isinstance(r, StampVerdict) else r.kind.value for r in results]


def test_a_single_stamp_far_ahead_within_the_horizon_is_dropped_and_the_stream_goes_on() -> None:
    clock = StreamClock(horizon=HORIZON)
    stream = [10.0 + 0.01 * k for k in range(10)]
    results = clock.run([*stream[:5], stream[4] + STRAY, *stream[5:]])
    assert _kinds(results) == ['accepted'] * 5 + ['future_stamp'] + ['accepted'] * 5
    assert isinstance(results[5], Rejection) and results[5].kind is RejectionKind.FUTURE_STAMP
    assert 'more than the horizon of its stream (1 s, from its recent gaps)' in results[5].reason
    assert clock.streams == 1 and clock.last == stream[-1]


def test_a_stream_that_pauses_goes_on_in_the_same_stream_after_three_samples() -> None:
    clock = StreamClock(horizon=HORIZON, confirm=3)
    before = [10.0 + 0.01 * k for k in range(5)]
    after = [40.0 + 0.01 * k for k in range(5)]        # the publisher was paused for 30 s
    assert _kinds(clock.run([*before, *after])) == ['accepted'] * 5 + ['future_stamp'] * 2 + ['accepted'] * 3
    assert clock.streams == 1


def test_a_slow_stream_is_judged_by_its_own_gaps() -> None:
    clock = StreamClock(horizon=HORIZON, confirm=3)
    results = clock.run([2.0 * k for k in range(8)])     # 0.5 Hz: every gap is longer than the 1 s leap
    assert _kinds(results) == ['accepted', 'future_stamp', 'future_stamp'] + ['accepted'] * 5
    assert clock.stream_leap() == 20.0 and clock.streams == 1
    assert _kinds(clock.run([14.0 + STRAY, 16.0])) == ['future_stamp', 'accepted']


def test_cpd_node_counts_a_motion_with_a_stray_stamp_in_it_once_and_learns_from_it(
        processes: ProcessGroup, ros_probe: RosProbe) -> None:
    proc = processes.start([CPD, '--ros-args', '-p', 'warn_period:=0.001'], name='cpd_node')
    segments: list[JointSegmentation] = []
    ros_probe.node.create_subscription(JointSegmentation, 'jointdep/segments', segments.append, state_qos(64))
    states = ros_probe.node.create_publisher(JointState, 'joint_states',
                                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    assert ros_probe.spin_until(lambda: states.get_subscription_count() > 0, 30.0), processes.output(proc)
    start, end, speed = 0.6, 2.3, 1.0                 # the key turned at 1 rad/s through its feedback band
    messages = []
    for k in range(220):                              # 100 Hz: 1.7 s of motion, then still
        t = 100.0 + 0.01 * k
        q = min(start + speed * 0.01 * k, end)
        moving = q < end
        effort = (0.30 if 1.27 <= q <= 1.62 else 0.05) if moving else 0.0
        msg = JointState(name=['drawer', 'key'], position=[0.0, q], velocity=[0.0, speed if moving else 0.0],
                         effort=[0.0, effort])
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), round((t - int(t)) * 1e9)
        messages.append(msg)
    stray = copy.deepcopy(messages[80])                # mid-motion, the same configuration, stamped +100 s
    stray.header.stamp.sec += int(STRAY)
    for msg in [*messages[:81], stray, *messages[81:]]:
        states.publish(msg)

    def learned() -> list[JointSegmentation]:
        return [m for m in segments if m.joint == 'key' and m.samples > 0]

    assert ros_probe.spin_until(lambda: learned(), 60.0), processes.output(proc)
    assert learned()[0].motions == 1, [(m.motions, m.samples) for m in segments if m.joint == 'key']
    output = processes.output(proc)
    assert 'future_stamp' in output and 'jumped' not in output, output
    assert 'counted as lost' not in output, output


def test_explore_records_the_stray_stamp_cpd_node_refused_per_kind_and_loses_no_motion(
        processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Path) -> None:
    namespace = 'stamps' + secrets.token_hex(4)
    topic = f'/{namespace}/joint_states'
    run_dir, record_path = tmp_path / 'run', tmp_path / 'run.json'
    latest: list[Any] = []
    ros_probe.node.create_subscription(JointState, topic, lambda m: latest.__setitem__(slice(None), [m]),
                                       sensor_qos(10))
    strays = ros_probe.node.create_publisher(JointState, topic,
                                             QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    proc = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--rate', '5', '--actions', '12',
                            '--candidates', '1000', '--namespace', namespace, '--run-dir', str(run_dir),
                            '--json', str(record_path)], name='explore')
    cpd_log = run_dir / 'cpd_node.log'

    def refused() -> bool:
        return cpd_log.exists() and 'future_stamp' in cpd_log.read_text()

    def send_stray() -> bool:
        """One joint state like the graph's latest, stamped STRAY s later (again until cpd_node counted one)."""
        if latest and not refused():
            stray = copy.deepcopy(latest[0])
            stray.header.stamp.sec += int(STRAY)
            strays.publish(stray)
        ros_probe.spin(0.3)
        return refused() or proc.poll() is not None

    assert ros_probe.spin_until(send_stray, RUN_LIMIT), processes.output(proc)
    assert refused(), processes.output(proc)
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    record = json.loads(record_path.read_text())
    assert record['status'] == 'completed'
    assert record['rejections']['cpd_node']['future_stamp'] >= 1, record['rejections']
    text = cpd_log.read_text()
    assert 'rejected inputs at exit: ' in text and 'jumped' not in text, text[-3000:]
