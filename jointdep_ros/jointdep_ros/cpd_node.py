"""Change points from the wrist F/T signal: per motion of a joint, eq. 10 + Bayesian detection, merged by eq. 7.

The border rule is the explorer's (jointdep_core.changepoint.stream, shared with the batch runner):
joint states are cut into motions of single joints, and every finished motion of a joint that moved
more than two bins re-learns that joint's profile. Its segmentation is published on
jointdep/segments (latched) after every finished motion, with the joint's motion count, so that a
planner can wait for the borders of the motion it just made. The first segmentations are published
when the first joint state arrives: a planner that sees them knows no motion will go unseen. With
them, every joint's latest segmentation goes out at once on jointdep/segments/latest (SegmentBorders,
latched, keep-last 1), under a revision that increases with every change (from the wall clock: across
restarts, too): a node that joins late has all borders at once. What it has heard of the stream (where
each joint was last heard, its motion count, whether a motion is in progress) goes out on
jointdep/segments/heard (HeardJoints, latched) every HEARD_PERIOD while joint states come: a planner tells
from it a motion whose joint states never reached this node (the joint heard elsewhere, uncounted).

The applied force along the joint (`force_mode`): `effort`, the effort of the moving joint on
joint_states (the wrist wrench projected on the joint by the robot side: fake_pr2, or the
proprioception of a real robot); or `sum`, the six components of the wrench topic summed, as in the
paper's PR2 experiment, averaged over each joint-state interval: the samples stamped after the
previous joint state up to this one, whichever stream this node happens to take first.
"""

from __future__ import annotations

import math
from collections import deque

from geometry_msgs.msg import WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState

from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.changepoint.journal import EntryKind, JournalEntry, MotionJournal, read_journal
from jointdep_core.changepoint.stream import BorderLearning, LearnedMotion, tracked
from jointdep_core.revisions import Revisions
from jointdep_core.world import World, load_world
from jointdep_msgs.msg import HeardJoints, JointSegmentation, SegmentBorders
from jointdep_node.names import HEARD, JOINT_STATES, SEGMENTS, SEGMENTS_LATEST, WRENCH
from jointdep_node.parameters import Spec, declare_all, integer_at_least, non_empty, one_of, positive, topic_name
from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, sensor_qos, state_qos
from jointdep_node.readiness import Readiness
from jointdep_node.rejections import WARN_PERIOD, Rejections
from jointdep_node.spinning import spin_node
from jointdep_ros.conversions import segmentation_to_msg
from jointdep_ros.validation import (JointRules, Rejection, StampVerdict, StreamClock, validate_joint_state,
                                     validate_wrench)

__all__ = ['PARAMETERS', 'CpdNode', 'main']

HEARD_PERIOD = 0.2     # [s, wall] between two HeardJoints while the stream goes on

# Every parameter of the node, with its default and check (config/*.yaml and the launch file use these).
PARAMETERS: dict[str, Spec] = {
    'world': Spec('pr2_cabinet', 'built-in world name or world YAML file (joint limits and bins)', non_empty,
                  read_only=True),
    'joint_states_topic': Spec(JOINT_STATES, 'positions, velocities and efforts of the furniture joints',
                               topic_name, read_only=True),
    'wrench_topic': Spec(WRENCH, 'geometry_msgs/WrenchStamped of the wrist F/T sensor (force_mode '
                         'sum)', topic_name, read_only=True),
    'force_mode': Spec('effort', 'effort: the moving joint\'s effort on joint_states (the wrench projected on the '
                       'joint); sum: the six wrench components summed (the paper\'s PR2 experiment)',
                       one_of('effort', 'sum'), read_only=True),
    'moving_speed': Spec(0.01, 'a joint faster than this [rad/s or m/s] is moving', positive, read_only=True),
    'settle_time': Spec(0.15, 'seconds all joints must be still before a motion counts as finished', positive,
                        read_only=True),
    'min_samples': Spec(20, 'motions with fewer joint-state samples are counted but not learned from',
                        integer_at_least(2), read_only=True),
    'catch_up_time': Spec(2.0, 'force_mode sum: seconds of joint states held back for wrench samples on their way',
                          positive),
    'warn_period': WARN_PERIOD,
    'stamp_horizon': Spec(600.0, 'a stream that leaps further ahead than this [s] starts a new stream; a single '
                          "sample far ahead of the stream's recent stamps is dropped at any distance", positive,
                          read_only=True),
    'journal': Spec('', 'motion journal (JSON lines): finished motions are written to it and relearned from it '
                    'at start, so a restarted node keeps its profiles ("": none)', read_only=True),
}


class CpdNode(Node):
    """Learns every joint's border profile from the motions it sees; publishes it after each motion."""

    def __init__(self) -> None:
        super().__init__('cpd_node')
        params = declare_all(self, PARAMETERS)
        self.world: World = load_world(params['world'])
        self._mode = str(params['force_mode'])
        self._learning = BorderLearning(self.world.joints, min_samples=int(params['min_samples']),
                                        moving_speed=float(params['moving_speed']),
                                        settle_time=float(params['settle_time']))
        self._index = {name: k for k, name in enumerate(self.world.names)}
        self._rules = JointRules.from_world(self.world)
        self.rejections = Rejections.of(self)
        self.streams = 0
        self._state_topic = str(params['joint_states_topic'])
        self._wrench_topic = str(params['wrench_topic'])
        self._state_clock = StreamClock(horizon=float(params['stamp_horizon']), topic_field='header.stamp')
        self._wrench_clock = StreamClock(horizon=float(params['stamp_horizon']), topic_field='header.stamp')
        self._moving_speed = float(params['moving_speed'])
        self._moving: str | None = None
        self._journal = MotionJournal(params['journal']) if params['journal'] else None
        self._revisions = Revisions(None)
        self._published: dict[str, JointSegmentation] = {}     # the segmentation last published of each joint
        self._names = list(self.world.names)
        self._positions = [joint.lower for joint in self.world.joints]
        self._held: deque[tuple[float, list[float], list[float], list[float]]] = deque()
        self._wrenches: deque[tuple[float, float]] = deque(maxlen=WRENCH_DEPTH)  # (stamp, summed components)
        self._wrench_last = 0.0
        self._last_known: dict[str, float] = {}     # each joint's position when the journal ends
        self._fed: tuple[float, list[float]] | None = None     # the last joint state given to the tracker
        self._fed_said: float | None = None                    # its stamp when HeardJoints last went out
        if self._journal is not None:
            self._replay()
        self._pub = self.create_publisher(JointSegmentation, SEGMENTS, state_qos(max(64, len(self.world.names))))
        self._borders_pub = self.create_publisher(SegmentBorders, SEGMENTS_LATEST, state_qos())
        self._heard_pub = self.create_publisher(HeardJoints, HEARD, state_qos())
        self.create_timer(HEARD_PERIOD, self._say_heard)
        if self._mode == 'sum':
            self.create_subscription(WrenchStamped, params['wrench_topic'], self._on_wrench,
                                     sensor_qos(WRENCH_DEPTH))
        self.create_subscription(JointState, params['joint_states_topic'], self._on_joint_state,
                                 sensor_qos(JOINT_STATE_DEPTH))
        self._heard = False
        self._readiness = Readiness(self, states=f'joint states on {self.resolve_topic_name(self._state_topic)}')
        self.get_logger().info(f"learning segments of {', '.join(self.world.names)} from "
                               f"{params['joint_states_topic']} (force {self._mode})")

    # --- input ---------------------------------------------------------------------------------
    def _on_wrench(self, msg: WrenchStamped) -> None:
        sample = validate_wrench(msg)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._wrench_topic, sample)
            return
        verdict = self._wrench_clock.check(sample.stamp)
        if isinstance(verdict, Rejection):
            self.rejections.reject(self._wrench_topic, verdict)
            return
        if verdict is StampVerdict.NEW_STREAM:
            self.get_logger().warning(f'{self._wrench_topic}: header.stamp jumped to {sample.stamp:.3f} s: '
                                      'starting a new wrench stream (simulator restart or looping bag?)')
            self._wrenches.clear()
        self._wrenches.append((sample.stamp, float(sample.force.sum() + sample.torque.sum())))
        self._release()

    def _on_joint_state(self, msg: JointState) -> None:
        sample = validate_joint_state(msg, self._rules)
        if isinstance(sample, Rejection):
            self.rejections.reject(self._state_topic, sample)
            return
        verdict = self._state_clock.check(sample.stamp)
        if isinstance(verdict, Rejection):
            self.rejections.reject(self._state_topic, verdict)
            return
        before: dict[str, float] | None = None
        if verdict is StampVerdict.NEW_STREAM:
            before = dict(zip(self._names, self._positions))
            lost = self._new_stream(sample.stamp)
            if lost is not None:
                del before[lost]                  # counted lost already: not twice
        index = self._index
        position = list(self._positions)
        velocity = [0.0] * len(index)
        effort = [math.nan] * len(index)
        velocities = sample.velocities.tolist() if sample.velocities is not None else None
        efforts = sample.efforts.tolist() if sample.efforts is not None else None
        for k, (name, q) in enumerate(zip(sample.names, sample.positions.tolist())):
            j = index[name]
            position[j] = q
            if velocities is not None:
                velocity[j] = velocities[k]
            if efforts is not None:
                effort[j] = efforts[k]
        self._positions = position
        if not self._heard:
            self._hear({name: position[index[name]] for name in sample.names})
        elif before is not None:
            self._publish(*self._count_unheard(before, {name: position[index[name]] for name in sample.names},
                                               'before the new stream was heard'))
        self._note_start(velocity)
        self._held.append((sample.stamp, position, velocity, effort))
        self._release()

    def _hear(self, positions: dict[str, float]) -> None:
        """The first joint state: publish every segmentation, which tells the planner this node hears the robot.

        After a restart, a joint that is not where the journal left it moved while this node was down: that
        motion is counted as lost, so a planner waiting for its count is not left waiting.
        """
        self._heard = True
        self._count_unheard(self._last_known, positions, 'while cpd_node was down')
        self._write(JournalEntry(EntryKind.HEARD, '', positions=dict(positions)))
        self._publish(*self.world.names)
        self._readiness.met('states')

    def _count_unheard(self, last: dict[str, float], now: dict[str, float], when: str) -> list[str]:
        """Count as lost each motion this node could not hear: a joint now away from where it was last heard (a
        restart of this node, or a simulator restart whose first samples went out before discovery matched
        us), so a planner waiting for its count is not left waiting; the joints counted."""
        counted = []
        for name, q in now.items():
            p = last.get(name)
            if p is not None and math.isfinite(p) and tracked(self._learning.learners[name].bin_width, p, q):
                self.get_logger().warning(f'{name} moved from {p:.4g} to {q:.4g} {when}: that motion is counted as '
                                          'lost')
                self._write(JournalEntry(EntryKind.LOST, name))
                self._learning.motions[name] += 1
                counted.append(name)
        return counted

    def _note_start(self, velocity: list[float]) -> None:
        """Journal the joint that starts to move (the tracker's rule), once per motion."""
        if self._journal is None or self._moving is not None:
            return
        speeds = [abs(v) for v in velocity]
        fastest = max(range(len(speeds)), key=speeds.__getitem__)
        if speeds[fastest] > self._moving_speed:
            self._moving = self._names[fastest]
            self._write(JournalEntry(EntryKind.STARTED, self._moving))

    def _write(self, entry: JournalEntry) -> None:
        if self._journal is None:
            return
        try:
            self._journal.append(entry)
        except ChangePointError as exc:
            self.get_logger().error(f'{exc}; journal off: a restart will not restore the profiles', once=True)
            self._journal = None

    def _new_stream(self, t: float) -> str | None:
        """The clock jumped (simulator restart, looping bag): forget the motion in progress and start over at `t`;
        the joint of that motion, counted as lost."""
        self.streams += 1
        self.get_logger().warning(f'{self._state_topic}: header.stamp jumped to {t:.3f} s: starting a new stream '
                                  '(simulator restart or looping bag?); the motion in progress is dropped')
        self._learning.tracker.reset()
        self._held.clear()
        if self._moving is not None:
            self._write(JournalEntry(EntryKind.LOST, self._moving))
            self._learning.motions[self._moving] += 1
            lost, self._moving = self._moving, None
            self._publish(lost)
            return lost
        return None

    def _replay(self) -> None:
        """Relearn every motion of the journal (a restart): the same profiles and motion counts as before."""
        assert self._journal is not None
        entries = read_journal(self._journal.path)
        open_start: str | None = None
        for entry in entries:
            if entry.kind is EntryKind.HEARD and entry.positions is not None:
                self._last_known.update(entry.positions)
            elif entry.kind is EntryKind.STARTED:
                open_start = entry.joint
            elif entry.kind is EntryKind.MOTION and entry.motion is not None and entry.joint in self._index:
                self._learning.learn(entry.motion)
                if entry.motion.position:
                    self._last_known[entry.joint] = entry.motion.position[-1]
                open_start = None
            elif entry.kind is EntryKind.LOST and entry.joint in self._index:
                self._learning.motions[entry.joint] += 1
                open_start = None
        if open_start is not None and open_start in self._index:
            self._write(JournalEntry(EntryKind.LOST, open_start))
            self._learning.motions[open_start] += 1
            self._last_known.pop(open_start, None)     # already counted: not again when it is heard elsewhere
        if entries:
            self.get_logger().warning(
                f'restored from the motion journal {self._journal.path}: motions '
                + ', '.join(f'{n} {c}' for n, c in self._learning.motions.items())
                + (f'; the motion of {open_start} in progress when the node stopped is counted as lost'
                   if open_start is not None else ''))

    def _release(self) -> None:
        """Feed held joint states to the border learning (sum mode: once the wrench stream has passed them)."""
        while self._held:
            t, position, velocity, effort = self._held[0]
            if self._mode == 'sum':
                newest = self._held[-1][0]
                wait = float(self.get_parameter('catch_up_time').value)
                last_wrench = self._wrench_clock.last if self._wrench_clock.last is not None else -math.inf
                if last_wrench < t and newest - t < wait:
                    return
                total, count = 0.0, 0
                while self._wrenches and self._wrenches[0][0] <= t:     # this state's interval
                    total += self._wrenches.popleft()[1]
                    count += 1
                if count:
                    self._wrench_last = total / count
                effort = [self._wrench_last] * len(effort)
            self._held.popleft()
            self._fed = (t, position)
            for motion in self._learning.tracker.add(t, position, velocity, effort):
                self._write(JournalEntry(EntryKind.MOTION, motion.joint, motion))
                self._moving = None
                self._report(self._learning.learn(motion))

    def _report(self, learned: LearnedMotion) -> None:
        count = self._learning.motions[learned.joint]
        if learned.learned:
            self.get_logger().info(f'motion {count} of {learned.joint}: {learned.samples} samples, '
                                   f'{learned.change_points} change points')
        else:
            self.get_logger().info(f'motion {count} of {learned.joint} not learned from: {learned.reason}')
        self._publish(learned.joint)

    def _say_heard(self) -> None:
        """HeardJoints, when joint states were given to the tracker since it last went out."""
        if self._fed is None or self._fed[0] == self._fed_said:
            return
        t, positions = self._fed
        self._fed_said = t
        msg = HeardJoints(idle=self._learning.tracker.moving is None, names=list(self._names),
                          positions=[float(q) for q in positions],
                          motions=[int(self._learning.motions[name]) for name in self._names])
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(round(t * 1e9)), 1_000_000_000)
        self._heard_pub.publish(msg)

    def _publish(self, *joints: str) -> None:
        """The segmentation of each of `joints` on jointdep/segments, then (if any) every joint's as new borders."""
        if not joints:
            return
        stamp = self.get_clock().now().to_msg()
        for joint in joints:
            msg = segmentation_to_msg(self._learning.segmentation(joint), stamp)
            msg.motions = self._learning.motions[joint]
            self._pub.publish(msg)
            self._published[joint] = msg
        borders = SegmentBorders(revision=self._revisions.next(),
                                 joints=[self._published[n] for n in self.world.names if n in self._published])
        borders.header.stamp = stamp
        self._borders_pub.publish(borders)


def main(args: list[str] | None = None) -> int:
    """Run the change-point node until Ctrl-C."""
    return spin_node('cpd_node', CpdNode, args)
