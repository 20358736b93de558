"""cpd_node: learns a key's border profile from a 1 kHz wrench stream, and survives NaNs and unknown joints."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from jointdep_core.segments import Segmentation
from jointdep_msgs.msg import JointSegmentation
from jointdep_node.processes import find_executable
from jointdep_ros.conversions import segmentation_from_msg
from jointdep_node.qos import state_qos
from jointdep_node.readiness import wait_ready
from waits import publish_until

CPD = str(find_executable('jointdep_ros', 'cpd_node'))
BAND = (1.27, 1.62)          # the pr2_cabinet key's feedback range
START, END, SPEED = 0.6, 2.3, 1.0


def _stamp(msg, t: float) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(t), int(round((t - int(t)) * 1e9))


def _stream(rng: np.random.Generator):
    """Time-ordered (t, kind, payload) of one key motion at 1 rad/s, then 0.4 s standing still."""
    duration = (END - START) / SPEED
    events = []
    for k in range(int((duration + 0.4) * 1000)):
        t = 100.0 + k * 1e-3
        q = min(START + SPEED * (k * 1e-3), END)
        moving = q < END
        friction = 0.30 if BAND[0] <= q <= BAND[1] else 0.05
        force = (friction if moving else 0.0) + 0.01 * rng.standard_normal()
        events.append((t, 'wrench', force))
        if k % 10 == 0:
            events.append((t, 'state', (q, SPEED if moving else 0.0)))
    return events


def _segments(ros_probe) -> dict[str, list[Segmentation]]:
    seen: dict[str, list[Segmentation]] = {}
    ros_probe.node.create_subscription(
        JointSegmentation, 'jointdep/segments',
        lambda m: seen.setdefault(m.joint, []).append(segmentation_from_msg(m)), state_qos(64))
    return seen


def _sum_mode_node(processes, ros_probe) -> tuple[Any, dict[str, list[Segmentation]], Any, Any]:
    """A cpd_node in force_mode sum, its segmentations, and deep publishers of wrenches and joint states it matched."""
    proc = processes.start([CPD, '--ros-args', '-p', 'warn_period:=0.001', '-p', 'force_mode:=sum',
                            '-p', 'catch_up_time:=20.0'], name='cpd_node')
    seen = _segments(ros_probe)
    deep = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
    wrenches = ros_probe.node.create_publisher(WrenchStamped, 'ft/r_gripper_motor', deep)
    states = ros_probe.node.create_publisher(JointState, 'joint_states', deep)
    assert ros_probe.spin_until(lambda: wrenches.get_subscription_count() and states.get_subscription_count(),
                                30.0), processes.output(proc)
    return proc, seen, wrenches, states


def _assert_the_band_was_learned(seen: dict[str, list[Segmentation]]) -> None:
    """The key's last segmentation has its borders at the feedback band's edges, and only there."""
    learned = seen['key'][-1]
    assert learned.samples > 0 and seen['drawer'][-1].samples == 0
    centres = learned.lower + (np.arange(learned.bins) + 0.5) * learned.bin_width
    border = learned.border_probability
    near_band = np.zeros(learned.bins, dtype=bool)
    for edge in BAND:
        near_band |= np.abs(centres - edge) < np.radians(4.0)
    inside_motion = (centres > START + 0.15) & (centres < END - 0.15)
    assert border[near_band].max() > 0.3, border[near_band]
    assert np.median(border[inside_motion & ~near_band]) < 0.05
    # untraversed bins keep the prior
    assert np.allclose(border[centres < START - 0.05], border[0])


def test_cpd_node_learns_the_feedback_band_and_counts_what_it_drops(processes, ros_probe) -> None:
    proc, seen, wrenches, states = _sum_mode_node(processes, ros_probe)
    assert seen == {}, 'segmentations published before any joint state was heard'

    rng = np.random.default_rng(3)
    good = nan = 0
    for t, kind, payload in _stream(rng):
        if kind == 'state':
            q, v = payload
            msg = JointState(name=['drawer', 'key', 'r_elbow_flex_joint'], position=[0.0, q, 0.3],
                             velocity=[0.0, v, 0.0])
            _stamp(msg, t)
            states.publish(msg)
            continue
        msg = WrenchStamped()
        _stamp(msg, t)
        if rng.random() < 0.01:
            msg.wrench.force.x = float('nan')
            nan += 1
        else:
            msg.wrench.force.x = payload
            good += 1
        wrenches.publish(msg)
    # a sample from the past: dropped too (and joint states with mismatched lengths, below)
    old = WrenchStamped()
    _stamp(old, 100.0)
    wrenches.publish(old)

    assert ros_probe.spin_until(lambda: len(seen.get('key', ())) >= 2, 30.0), processes.output(proc)
    # the first joint state made it publish the initial, constant segmentations of both joints (latched)
    assert seen['key'][0].samples == 0 and set(seen) == {'drawer', 'key'}
    wait_ready(ros_probe, ['cpd_node'], 30.0)        # and it says so on its latched ~/ready
    _assert_the_band_was_learned(seen)

    # the old sample was published last on its topic: once it is counted, the node has worked through the
    # wrench stream. The bad joint state went out on another topic, taken in no fixed order, and one warning
    # line (throttled) may stand for two rejections: bad joint states go out until a line counts both.
    def counts() -> str:
        lines = re.findall(r'so far: (.*)', processes.output(proc))
        return lines[-1] if lines else ''

    publish_until(ros_probe, lambda: states.publish(JointState(name=['key'], position=[1.0, 2.0])),
                  lambda: 'out_of_order 1' in counts() and re.search(r'length_mismatch [1-9]', counts()), 30.0)
    output, last = processes.output(proc), counts()
    assert proc.poll() is None, output
    assert f'non_finite {nan}' in last, last
    # the arm joint next to the furniture's is left out, not a reason to drop the state
    assert 'unknown_name' not in last, last
    assert 'ft/r_gripper_motor: rejected: wrench.force.x is nan' in output
    # nothing of the stream was lost: every joint state of the motion (while moving, then until it settled) reached
    # the tracker (the wrench samples are averaged per joint-state interval)
    moving_states = sum(1 for _t, kind, payload in _stream(np.random.default_rng(3))
                        if kind == "state" and payload[1] > 0)
    motion = re.search(r'motion 1 of key: (\d+) samples', output)
    assert motion is not None, output
    assert moving_states <= int(motion.group(1)) <= moving_states + 20, (moving_states, motion.group(1))


def test_the_wrench_of_each_interval_is_its_own_when_the_joint_states_come_after_the_whole_f_t_stream(
        processes, ros_probe) -> None:
    """force_mode sum: the two streams reach the node in no fixed order (a busy executor took the F/T stream
    ahead once, and every joint state got the same mean); each state must average the samples of its own
    interval, by stamp."""
    proc, seen, wrenches, states = _sum_mode_node(processes, ros_probe)
    events = _stream(np.random.default_rng(7))
    for t, kind, force in events:
        if kind == 'wrench':
            msg = WrenchStamped()
            _stamp(msg, t)
            msg.wrench.force.x = force
            wrenches.publish(msg)
    # a sample from the past, published last: once it is refused, the node has taken the whole F/T stream
    old = WrenchStamped()
    _stamp(old, 50.0)
    wrenches.publish(old)
    assert ros_probe.spin_until(lambda: 'header.stamp 50.000000 is not after' in processes.output(proc), 60.0), \
        processes.output(proc)
    for t, kind, payload in events:
        if kind == 'state':
            msg = JointState(name=['drawer', 'key'], position=[0.0, payload[0]], velocity=[0.0, payload[1]])
            _stamp(msg, t)
            states.publish(msg)
    assert ros_probe.spin_until(lambda: len(seen.get('key', ())) >= 2, 60.0), processes.output(proc)
    _assert_the_band_was_learned(seen)
    assert proc.poll() is None


def test_a_joint_moved_while_the_stream_was_broken_is_counted_as_a_lost_motion(processes, ros_probe) -> None:
    """A simulator restart: the new stream's first samples went out before discovery matched cpd_node, so the
    motion in them was never heard; its count must still go up, or a planner waiting for it waits for ever."""
    proc = processes.start([CPD, '--ros-args', '-p', 'force_mode:=effort'], name='cpd_node')
    counts: dict[str, list[int]] = {}
    ros_probe.node.create_subscription(JointSegmentation, 'jointdep/segments',
                                       lambda m: counts.setdefault(m.joint, []).append(int(m.motions)), state_qos(64))
    states = ros_probe.node.create_publisher(JointState, 'joint_states', QoSProfile(depth=1000))
    assert ros_probe.spin_until(lambda: states.get_subscription_count() > 0, 30.0), processes.output(proc)

    def publish(t: float, key: float) -> None:
        msg = JointState(name=['drawer', 'key'], position=[0.0, key], velocity=[0.0, 0.0], effort=[0.0, 0.0])
        _stamp(msg, t)
        states.publish(msg)

    for k in range(50):                       # the old stream: everything still, key at 0.5
        publish(100.0 + 0.01 * k, 0.5)
    assert ros_probe.spin_until(lambda: 'key' in counts, 30.0), processes.output(proc)
    for k in range(50):                       # the new stream, 60 s back: key at 1.8, its motion never heard
        publish(40.0 + 0.01 * k, 1.8)
    assert ros_probe.spin_until(lambda: counts['key'][-1] == 1, 30.0), processes.output(proc)
    assert 'key moved from 0.5 to 1.8 before the new stream was heard' in processes.output(proc)
    assert counts['drawer'][-1] == 0
