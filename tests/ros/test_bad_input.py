"""Every node survives bad input: it drops the message with a throttled warning naming the topic and the field.

One process per node takes every kind of bad message in turn (NaN, infinity, 1e308, lengths that
disagree, unknown, duplicated and malformed joint names, empty and oversized messages, positions
outside the limits, stamps far in the future or going backwards, wrong segmentation grids). Each
bad message is published until the node's warning about it appears (a match does not guarantee
delivery of the first message); then the node must still be running, what it holds must be
unchanged (cpd_node learns exactly the good motion, belief_node's state and observation log hold
nothing rejected, maxce_node still lacks the configuration only bad messages carried, fake_pr2 has
not moved), and good input afterwards is still taken. Services and the action answer bad requests
with success false (an outcome) and a message that names the problem.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from rclpy.action import ActionClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from jointdep_core.belief import Belief
from jointdep_core.observations import Observation, read_observation_log
from jointdep_core.world import load_world
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.msg import DependencyBelief, JointDependency, JointSegmentation, LockingObservation
from jointdep_msgs.srv import GetBeliefState, QueryLockingState
from jointdep_node.moves import Refusals
from jointdep_node.processes import find_executable
from jointdep_node.qos import observation_qos, state_qos
from jointdep_node.readiness import ReadinessWatch
from jointdep_ros.conversions import observation_to_msg, segmentation_to_msg
from jointdep_node.qos import service_qos
from bad_messages import (BAD_JOINT_STATES, BAD_WRENCHES, HUGE, INF, NAN, TIMEOUT, LogWatch, set_stamp, state_msg,
                          wrench_msg)
from waits import publish_until, publish_until_ready

CPD = str(find_executable('jointdep_ros', 'cpd_node'))
BELIEF_NODE = str(find_executable('jointdep_ros', 'belief_node'))
MAXCE = str(find_executable('jointdep_ros', 'maxce_node'))
ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))
FAKE_PR2 = str(find_executable('jointdep_sim', 'fake_pr2'))
WORLD = load_world('pr2_cabinet')


class _Stream:
    """The probe's joint states and wrenches to cpd_node, stamped by a clock the test sets (may jump back)."""

    def __init__(self, probe: Any) -> None:
        deep = QoSProfile(depth=20000, reliability=ReliabilityPolicy.RELIABLE)
        self.states = probe.node.create_publisher(JointState, 'joint_states', deep)
        self.wrenches = probe.node.create_publisher(WrenchStamped, 'ft/r_gripper_motor', deep)
        self.t = 100.0
        self.key = 0.6
        self.rng = np.random.default_rng(5)

    def still(self, seconds: float) -> None:
        self.motion(self.key, seconds)

    def motion(self, end: float, settle: float = 0.4, speed: float = 1.0) -> int:
        """The key from where it is to `end` (1 kHz wrenches, 100 Hz states), then `settle` s still; moving states."""
        start, sign = self.key, 1.0 if end >= self.key else -1.0
        duration = abs(end - start) / speed
        moving_states = 0
        for k in range(int(round((duration + settle) * 1000))):
            t = self.t + k * 1e-3
            q = start + sign * min(speed * k * 1e-3, abs(end - start))
            moving = abs(q - start) < abs(end - start)
            friction = 0.30 if 1.27 <= q <= 1.62 else 0.05
            self.wrenches.publish(wrench_msg(t, ((friction if moving else 0.0) + 0.01 * self.rng.standard_normal(),
                                                 0.0, 0.0)))
            if k % 10 == 0:
                self.states.publish(state_msg(['drawer', 'key'], [0.0, q], [0.0, sign * speed if moving else 0.0], t=t))
                moving_states += moving
        self.t += (duration + settle) + 1e-3
        self.key = end
        return moving_states


def test_cpd_node_drops_every_bad_sample_and_learns_the_good_motions_also_after_a_clock_jump(
        processes, ros_probe) -> None:
    proc = processes.start([CPD, '--ros-args', '-p', 'warn_period:=0.001', '-p', 'force_mode:=sum'],
                           name='cpd_node')
    log = LogWatch(processes, proc, ros_probe)
    segments: dict[str, list[JointSegmentation]] = {}
    ros_probe.node.create_subscription(JointSegmentation, 'jointdep/segments',
                                       lambda m: segments.setdefault(m.joint, []).append(m), state_qos(64))
    stream = _Stream(ros_probe)
    assert ros_probe.spin_until(lambda: stream.states.get_subscription_count()
                                and stream.wrenches.get_subscription_count(), TIMEOUT), log.text()

    def good_state() -> None:
        stream.still(0.01)
    publish_until_ready(ros_probe, good_state, 'cpd_node')
    assert ros_probe.spin_until(lambda: {'drawer', 'key'} <= set(segments), TIMEOUT)

    last = stream.t - 0.011           # the stamp of the last accepted joint state (and wrench)
    for label, msg, text in BAD_JOINT_STATES:
        bad = set_stamp(msg, stream.t) if label != 'negative stamp' else msg
        log.publish_until(lambda: stream.states.publish(bad), 'joint_states: rejected: ' + re.escape(text))
    for stamp, pattern in ((last + 1e6, r'is \d+\.\d+ s after the last sample .* more than the horizon'),
                           (last - 1.0, r'is not after the last sample')):
        stamped = r': rejected: header\.stamp [\d.]+ ' + pattern
        bad = state_msg(['drawer', 'key'], [0.0, 1.0], t=stamp)
        log.publish_until(lambda: stream.states.publish(bad), 'joint_states' + stamped)
        wrench = wrench_msg(stamp)
        log.publish_until(lambda: stream.wrenches.publish(wrench), 'ft/r_gripper_motor' + stamped)
    for _label, msg, text in BAD_WRENCHES:
        bad = set_stamp(msg, stream.t)
        log.publish_until(lambda: stream.wrenches.publish(bad), 'ft/r_gripper_motor: rejected: ' + re.escape(text))
    assert segments['drawer'][-1].motions == 0 and segments['key'][-1].motions == 0

    # the good motion after all of that is learned from its own samples only (100,000 names cost nothing later)
    after = log.mark()
    moving = stream.motion(1.3)
    samples = int(log.wait(r'motion 1 of key: (\d+) samples', after).group(1))
    assert moving <= samples <= moving + 20, (moving, samples)
    assert ros_probe.spin_until(lambda: segments['key'][-1].motions == 1, TIMEOUT)
    assert segments['key'][-1].samples > 0 and segments['drawer'][-1].motions == 0
    counts = re.findall(r'so far: (.*)', log.text())[-1]
    for kind in ('oversized', 'empty', 'length_mismatch', 'malformed_name', 'duplicate_name', 'unknown_name',
                 'non_finite', 'out_of_range', 'outside_limits', 'bad_stamp', 'future_stamp', 'out_of_order'):
        assert kind in counts, (kind, counts)

    # the clock jumps back (a simulator restart): a new stream, and its good motion is learned too
    after = log.mark()
    stream.t = 10.0
    stream.still(0.1)
    stream.motion(0.6)
    log.wait(r'joint_states: header\.stamp jumped to 10\.\d+ s: starting a new stream', after)
    log.wait(r'ft/r_gripper_motor: header\.stamp jumped to 10\.\d+ s: starting a new wrench stream', after)
    log.wait(r'motion 2 of key: \d+ samples, \d+ change points', after)
    assert ros_probe.spin_until(lambda: segments['key'][-1].motions == 2, TIMEOUT)
    assert proc.poll() is None


def _observation(joint: str = 'drawer', names: list[str] | None = None, positions: list[float] | None = None,
                 p_wrong: float = 0.0) -> LockingObservation:
    return LockingObservation(step=0, joint=joint, locked=True, names=['drawer', 'key'] if names is None else names,
                              positions=[0.0, 1.0] if positions is None else positions, source='sim',
                              p_wrong=p_wrong)


BAD_OBSERVATIONS: list[tuple[str, LockingObservation, str]] = [
    ('unknown joint', _observation('door'), "joint 'door' is not a joint of this world (known: drawer, key)"),
    ('empty joint', _observation(''), "joint '' is not a joint name"),
    ('malformed joint', _observation('drawer\n'), "joint 'drawer\\n' is not a joint name"),
    ('nan position', _observation(positions=[0.0, NAN]), 'positions[1] (key) is nan, not a finite number'),
    ('inf position', _observation(positions=[INF, 1.0]), 'positions[0] (drawer) is inf, not a finite number'),
    ('overflowing position', _observation(positions=[0.0, 1e308]), 'positions[1] (key) is 1e+308, beyond +-1000'),
    ('fewer positions', _observation(positions=[0.0]), "observation of 'drawer': 2 names but 1 positions"),
    ('duplicated name', _observation(names=['drawer', 'drawer']), "names[1] 'drawer' appears twice"),
    ('unknown name', _observation(names=['drawer', 'lid']), "names: 'lid' is not a joint of this world"),
    ('missing joint', _observation(names=['drawer'], positions=[0.0]), "observation of 'drawer': names lacks key"),
    ('empty configuration', _observation(names=[], positions=[]),
     "names is empty: the observation of 'drawer' has no configuration"),
    ('oversized', _observation(names=['drawer', 'key'] + [f'j{k}' for k in range(HUGE - 2)], positions=[0.0] * HUGE),
     f'{HUGE} entries in names/positions, more than 1000'),
    ('outside the limits', _observation(positions=[5.0, 1.0]),
     'positions[0] (drawer) is 5, outside its limits [0, 0.35] by more than 0.05'),
    ('bad p_wrong', _observation(p_wrong=0.7), 'p_wrong is 0.7, outside [0, 0.5)'),
    ('nan p_wrong', _observation(p_wrong=NAN), 'p_wrong is nan, outside [0, 0.5)'),
]


def _segmentation(joint: str = 'key', **fields: Any) -> JointSegmentation:
    msg = segmentation_to_msg(Belief(WORLD).segmentation('key'))
    msg.joint = joint
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


KEY = Belief(WORLD).segmentation('key')
BAD_SEGMENTATIONS: list[tuple[str, JointSegmentation, str]] = [
    ('wrong number of bins', _segmentation(upper=KEY.lower + 10 * KEY.bin_width, border_probability=[0.1] * 10),
     f"segmentation of 'key': 10 bins, but this world's 'key' has {KEY.bins}"),
    ('bins disagree with the grid', _segmentation(border_probability=[0.1] * 10),
     f"segmentation of 'key': 10 border probabilities, but lower, upper and bin_width make {KEY.bins} bins"),
    ('unknown joint', _segmentation('door'), "joint 'door' is not a joint of this world"),
    ('empty joint', _segmentation(''), "joint '' is not a joint name"),
    ('no bins', _segmentation(border_probability=[]), "segmentation of 'key': border_probability is empty"),
    ('oversized', _segmentation(border_probability=[0.1] * (2 * HUGE)),
     f"segmentation of 'key': {2 * HUGE} bins, more than 100000"),
    ('nan grid', _segmentation(bin_width=NAN), f"segmentation of 'key': lower={KEY.lower}, upper={KEY.upper}, "
     'bin_width=nan is not a grid (need finite lower < upper, bin_width > 0)'),
    ('too fine a grid', _segmentation(bin_width=1e-12),
     "segmentation of 'key': bin_width=1e-12 gives more than 100000 bins"),
    ('nan probability', _segmentation(border_probability=[0.1] * 3 + [NAN] + [0.1] * (KEY.bins - 4)),
     "segmentation of 'key': border_probability[3] is nan, outside [0, 1]"),
    ('probability above 1', _segmentation(border_probability=[1.5] + [0.1] * (KEY.bins - 1)),
     "segmentation of 'key': border_probability[0] is 1.5, outside [0, 1]"),
]


def test_belief_node_rejects_bad_observations_and_segmentations_without_touching_belief_or_log(
        processes, ros_probe, tmp_path) -> None:
    path = tmp_path / 'obs.jsonl'
    proc = processes.start([BELIEF_NODE, '--ros-args', '-p', f'log:={path}', '-p', 'warn_period:=0.001'],
                           name='belief_node')
    log = LogWatch(processes, proc, ros_probe)
    beliefs: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, 'jointdep/belief', beliefs.append, state_qos())
    observations = ros_probe.node.create_publisher(LockingObservation, 'jointdep/observations', observation_qos())
    segments = ros_probe.node.create_publisher(JointSegmentation, 'jointdep/segments', state_qos(64))
    state = ros_probe.node.create_client(GetBeliefState, 'jointdep/belief_state')
    assert state.wait_for_service(timeout_sec=TIMEOUT), log.text()
    assert ros_probe.spin_until(lambda: beliefs and observations.get_subscription_count()
                                and segments.get_subscription_count(), TIMEOUT), log.text()
    start = ros_probe.call(state, GetBeliefState.Request(), TIMEOUT)

    for _label, msg, text in BAD_OBSERVATIONS:
        log.publish_until(lambda: observations.publish(msg), 'jointdep/observations: rejected: ' + re.escape(text))
    for _label, msg, text in BAD_SEGMENTATIONS:
        log.publish_until(lambda: segments.publish(msg), 'jointdep/segments: rejected: ' + re.escape(text))

    held = ros_probe.call(state, GetBeliefState.Request(), TIMEOUT)
    assert held.revision == start.revision and list(held.observations) == [] and list(held.segmentations) == []
    assert [b.revision for b in beliefs] == [start.revision]
    assert read_observation_log(path).observations == ()
    counts = re.findall(r'so far: (.*)', log.text())[-1]
    for kind in ('oversized', 'empty', 'length_mismatch', 'malformed_name', 'duplicate_name', 'unknown_name',
                 'missing_name', 'non_finite', 'out_of_range', 'outside_limits', 'wrong_bins', 'bad_probability'):
        assert kind in counts, (kind, counts)

    # good input afterwards is taken at once: one observation, one segmentation, each one new revision
    good = Observation(0, 'drawer', True, {'drawer': 0.0, 'key': 1.0}, 'sim')
    publish_until(ros_probe, lambda: observations.publish(observation_to_msg(good)),
                  lambda: any(b.observations == 1 for b in beliefs), TIMEOUT)
    publish_until(ros_probe, lambda: segments.publish(_segmentation()),
                  lambda: beliefs[-1].revision == start.revision + 2, TIMEOUT)
    held = ros_probe.call(state, GetBeliefState.Request(), TIMEOUT)
    assert held.revision == start.revision + 2 and len(held.observations) == 1
    assert [s.joint for s in held.segmentations] == ['key']
    assert read_observation_log(path).observations == (good,)
    reset = ros_probe.node.create_client(Trigger, 'jointdep/reset')
    assert reset.wait_for_service(timeout_sec=TIMEOUT)
    assert ros_probe.wait_future(reset.call_async(Trigger.Request()), TIMEOUT).success
    assert proc.poll() is None


def test_maxce_node_ignores_bad_joint_states_and_beliefs(processes, ros_probe) -> None:
    proc = processes.start([MAXCE, '--ros-args', '-p', 'server_wait:=600.0', '-p', 'warn_period:=0.001'],
                           name='maxce_node')
    log = LogWatch(processes, proc, ros_probe)
    readiness = ReadinessWatch(ros_probe.node, ['maxce_node'])
    states = ros_probe.node.create_publisher(JointState, 'joint_states', 10)
    beliefs = ros_probe.node.create_publisher(DependencyBelief, 'jointdep/belief/latest', state_qos())
    assert ros_probe.spin_until(lambda: states.get_subscription_count() and beliefs.get_subscription_count(),
                                TIMEOUT), log.text()
    for label, msg, text in BAD_JOINT_STATES:
        if label == 'negative stamp':    # maxce_node takes the configuration, not a stream: stamps are not read
            continue
        log.publish_until(lambda: states.publish(msg), 'joint_states: rejected: ' + re.escape(text))
    foreign = DependencyBelief(revision=7, joints=[JointDependency(joint='door', candidates=['independent'],
                                                                   probability=[1.0])])
    log.publish_until(lambda: beliefs.publish(foreign), r'jointdep/belief/latest: rejected: joints names 1 '
                                                        'joints, not those of pr2_cabinet')
    crowded = DependencyBelief(revision=8, joints=[JointDependency(joint='key')] * 10_000)
    log.publish_until(lambda: beliefs.publish(crowded), r'jointdep/belief/latest: rejected: joints names 10000 joints')
    # every bad state named the key with a good position: none was taken, so the key is still missing
    drawer_only = JointState(name=['drawer', 'r_elbow_flex_joint'], position=[0.1, 0.3])
    publish_until(ros_probe, lambda: states.publish(drawer_only),
                  lambda: any(w.startswith('joint states of key (') for w in readiness.waiting().get('maxce_node', ())))
    assert proc.poll() is None


def _query(client: Any, joint: str) -> Any:
    return client.call_async(QueryLockingState.Request(joint=joint))


BAD_JOINT_NAMES = [('', "joint '' is not a joint name"),
                   ('lid', "joint 'lid' is not a joint of this world (known: drawer, key)"),
                   ('drawer\n', "joint 'drawer\\n' is not a joint name"),
                   (' key', "joint ' key' is not a joint name"),
                   ('x' * HUGE, "joint 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...' is not a joint name")]

BAD_GOALS: list[tuple[str, list[str], list[float], int, str]] = [
    ('unknown joint', ['lid'], [0.1], MoveJoints.Result.REJECTED_INVALID, "unknown joint 'lid'; known joints: "),
    ('duplicated joint', ['key', 'key'], [1.0, 2.0], MoveJoints.Result.REJECTED_INVALID,
     'a joint is named twice: key'),
    ('lengths differ', ['key'], [1.0, 2.0], MoveJoints.Result.REJECTED_INVALID,
     'names (1) and positions (2) differ in length'),
    ('nan target', ['key'], [NAN], MoveJoints.Result.REJECTED_INVALID, 'target of key is not finite'),
    ('inf target', ['drawer'], [INF], MoveJoints.Result.REJECTED_INVALID, 'target of drawer is not finite'),
    ('overflowing target', ['key'], [1e308], MoveJoints.Result.REJECTED_LIMITS,
     'target 1e+308 of key is outside its limits [0, 3.1416]'),
    ('outside the limits', ['drawer'], [0.9], MoveJoints.Result.REJECTED_LIMITS,
     'target 0.9 of drawer is outside its limits [0, 0.35]'),
    ('empty goal', [], [], MoveJoints.Result.REJECTED_INVALID, 'names is empty: nothing to move'),
    ('oversized goal', [f'j{k // 2}' for k in range(HUGE)], [0.0] * HUGE, MoveJoints.Result.REJECTED_INVALID,
     f'{HUGE} names, but only 2 joints can be moved'),
]


def test_oracle_and_fake_pr2_refuse_bad_requests_and_goals_and_answer_twenty_at_once(processes, ros_probe) -> None:
    sim = processes.start([FAKE_PR2, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'rate:=4.0'], name='fake_pr2')
    oracle = processes.start([ORACLE, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'timeout:=30.0'],
                             name='oracle_node')
    truth = ros_probe.node.create_client(QueryLockingState, 'fake_pr2/locking_state')
    client = ros_probe.node.create_client(QueryLockingState, 'jointdep/oracle/query', qos_profile=service_qos())
    mover = ActionClient(ros_probe.node, MoveJoints, 'fake_pr2/move_joints')
    refusals = Refusals(ros_probe.node, 'fake_pr2/move_joints')
    assert truth.wait_for_service(timeout_sec=TIMEOUT) and client.wait_for_service(timeout_sec=TIMEOUT), \
        processes.output(sim) + processes.output(oracle)
    ros_probe.responses_reach(client, TIMEOUT)
    ros_probe.responses_reach(truth, TIMEOUT)
    assert mover.wait_for_server(timeout_sec=TIMEOUT)
    ros_probe.goal_responses_reach(mover, TIMEOUT)   # an empty goal moves nothing
    before = ros_probe.wait_future(_query(truth, 'drawer'), TIMEOUT)
    assert before.success and before.locked

    for joint, text in BAD_JOINT_NAMES:
        answer = ros_probe.wait_future(_query(client, joint), TIMEOUT)
        assert not answer.success and answer.message == text, (joint[:20], answer.message)
        answer = ros_probe.wait_future(_query(truth, joint), TIMEOUT)
        assert not answer.success and "unknown joint" in answer.message, (joint[:20], answer.message)

    for label, names, positions, outcome, text in BAD_GOALS:     # each rejected at the goal response, its reason read
        goal = MoveJoints.Goal(names=names, positions=positions, max_velocity=0.0)
        refused = ros_probe.rejected(mover, refusals, goal, TIMEOUT)
        assert refused.outcome == outcome and text in refused.message, (label, refused)
    for speed in (NAN, -1.0):
        goal = MoveJoints.Goal(names=['key'], positions=[1.0], max_velocity=speed)
        refused = ros_probe.rejected(mover, refusals, goal, TIMEOUT)
        assert refused.outcome == MoveJoints.Result.REJECTED_INVALID and 'max_velocity' in refused.message, refused
    after = ros_probe.wait_future(_query(truth, 'drawer'), TIMEOUT)
    assert list(after.positions) == pytest.approx(list(before.positions), abs=1e-3), 'a rejected goal moved a joint'

    # 20 queries at once, good and bad mixed: every one answered, the good ones with the truth
    joints = ['drawer', 'key', '', 'lid'] * 5
    futures = [_query(client, joint) for joint in joints]
    assert ros_probe.spin_until(lambda: all(f.done() for f in futures), 60.0), \
        f'{sum(f.done() for f in futures)} of {len(futures)} answered'
    answers = [f.result() for f in futures]
    assert [a.success for a in answers] == [j in WORLD.names for j in joints], [a.message for a in answers]
    assert all(a.message for a, j in zip(answers, joints) if j not in WORLD.names)
    assert [a.locked for a, j in zip(answers, joints) if j == 'drawer'] == [True] * 5

    # and a good goal still moves the furniture
    handle = ros_probe.wait_future(mover.send_goal_async(MoveJoints.Goal(names=['key'], positions=[1.45])), TIMEOUT)
    answer = ros_probe.wait_future(handle.get_result_async(), 60.0)
    assert answer.result.outcome == MoveJoints.Result.REACHED, answer.result.message
    assert not ros_probe.wait_future(_query(client, 'drawer'), TIMEOUT).locked
    assert sim.poll() is None and oracle.poll() is None
