"""Border learning from a stream of joint states: cut it into motions, learn each joint's profile per motion.

This is the one rule of when borders are re-learned and from what signal, run alike by cpd_node
(on /joint_states) and by the batch experiment (on the simulator's joint states at the same rate):
a motion of a joint starts when it moves faster than `moving_speed`, ends when every joint has been
still for `settle_time` (or another joint starts to move), is counted, and is learned from if the
joint moved more than `MIN_LEARNED_BINS` bins; its samples' effort (the wrist wrench projected on the joint,
eq. 10's applied force) goes to the joint's JointProfileLearner.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.changepoint.learner import JointProfileLearner
from jointdep_core.segments import Segmentation
from jointdep_core.world_types import Joint

__all__ = ['MIN_LEARNED_BINS', 'MIN_TRACKED_BINS', 'BorderLearning', 'LearnedMotion', 'MotionTracker',
           'TrackedMotion', 'learned_from', 'tracked']

# A motion is learned from only if its joint moved more than this many bins: shorter motions carry
# no border information the edge rules of the learner (EDGE_BINS, END_EDGE_BINS) would keep.
MIN_LEARNED_BINS = 2.0
# A motion is counted only if it spans more than this many bins, and a planner waits for the count of
# every motion whose start and end lie further apart (see `tracked`): both sides apply one threshold to
# (almost) the same number, so a push against a lock that moves a joint by a hair is never counted by
# one side alone. Any commanded motion this long passes MOVING_SPEED.
MIN_TRACKED_BINS = 0.1
MOVING_SPEED = 0.01      # [rad/s or m/s] a joint faster than this is moving
SETTLE_TIME = 0.15       # [s] all joints still this long ends a motion
MIN_SAMPLES = 20         # motions with fewer samples are counted but not learned from
BUFFER_TIME = 120.0      # [s] a motion longer than this is cut


@dataclass
class TrackedMotion:
    """The samples of one motion of one joint: time [s], position, velocity, applied force."""

    joint: str
    t: list[float] = field(default_factory=list)
    position: list[float] = field(default_factory=list)
    velocity: list[float] = field(default_factory=list)
    force: list[float] = field(default_factory=list)
    still_since: float | None = None

    @property
    def extent(self) -> float:
        """How far the joint moved over the motion [rad | m]."""
        return max(self.position) - min(self.position) if self.position else 0.0


@dataclass(frozen=True)
class LearnedMotion:
    """What one finished motion did to its joint's profile: `learned` False if it was too short or failed."""

    joint: str
    samples: int
    learned: bool
    change_points: int
    reason: str
    segmentation: Segmentation


def learned_from(bin_width: float, extent: float) -> bool:
    """Whether a motion over `extent` [rad | m] re-learns its joint's borders (MIN_LEARNED_BINS)."""
    return extent > MIN_LEARNED_BINS * bin_width


def tracked(bin_width: float, start: float, end: float) -> bool:
    """Whether a motion from `start` to `end` is one the tracker finishes and counts (MIN_TRACKED_BINS)."""
    return abs(end - start) > MIN_TRACKED_BINS * bin_width


class MotionTracker:
    """Cuts a joint-state stream (all joints, increasing time) into motions of single joints."""

    def __init__(self, names: Sequence[str], *, moving_speed: float = MOVING_SPEED,
                 settle_time: float = SETTLE_TIME, buffer_time: float = BUFFER_TIME,
                 min_extent: Sequence[float] | None = None) -> None:
        """`names` of the joints in the order of the arrays given to `add`; a finished motion over no more than
        its joint's `min_extent` [rad | m] is dropped (a push against a lock, a twitch), never counted."""
        for label, value in (('moving_speed', moving_speed), ('settle_time', settle_time),
                             ('buffer_time', buffer_time)):
            if not (math.isfinite(value) and value > 0.0):
                raise ChangePointError(f'{label}: need a finite value > 0, got {value!r}')
        self.names = tuple(names)
        self.moving_speed, self.settle_time, self.buffer_time = moving_speed, settle_time, buffer_time
        self.min_extent = tuple(min_extent) if min_extent is not None else (0.0,) * len(self.names)
        self._motion: TrackedMotion | None = None
        self._start = 0.0

    def reset(self) -> None:
        """Forget the motion in progress (a new stream: the clock jumped back)."""
        self._motion = None

    @property
    def moving(self) -> str | None:
        """The joint of the motion in progress; None while idle (every motion so far is finished)."""
        return self._motion.joint if self._motion is not None else None

    def add(self, t: float, position: Sequence[float], velocity: Sequence[float],
            force: Sequence[float]) -> list[TrackedMotion]:
        """One sample of every joint; returns the motions this sample finished (at most two).

        Plain Python over the few joints: this runs for every joint state (1 kHz of wall time at 10 x).
        """
        threshold = self.moving_speed
        fastest, fastest_speed, any_moving = -1, threshold, False
        current = self.names.index(self._motion.joint) if self._motion is not None else -1
        current_moving = False
        for index, v in enumerate(velocity):
            speed = abs(v)
            if speed > threshold:            # False for NaN
                any_moving = True
                current_moving = current_moving or index == current
                if speed > fastest_speed:
                    fastest, fastest_speed = index, speed
        finished: list[TrackedMotion] = []
        motion = self._motion
        if motion is not None and any_moving and not current_moving:
            finished.append(motion)
            motion = self._motion = None
        if motion is None:
            if not any_moving:
                return finished
            motion = self._motion = TrackedMotion(self.names[fastest])
            current = fastest
            self._start = t
        motion.t.append(t)
        motion.position.append(float(position[current]))
        motion.velocity.append(float(velocity[current]))
        motion.force.append(float(force[current]))
        if any_moving:
            motion.still_since = None
        elif motion.still_since is None:
            motion.still_since = t
        if ((motion.still_since is not None and t - motion.still_since >= self.settle_time)
                or t - self._start > self.buffer_time):
            finished.append(motion)
            self._motion = None
        return [m for m in finished if m.extent > self.min_extent[self.names.index(m.joint)]]


class BorderLearning:
    """Every joint's JointProfileLearner fed by a MotionTracker: the border rule of the explorer."""

    def __init__(self, joints: Sequence[Joint], *, min_samples: int = MIN_SAMPLES,
                 moving_speed: float = MOVING_SPEED, settle_time: float = SETTLE_TIME) -> None:
        """Learners for `joints`, in the order of the arrays given to `add`."""
        self.joints = {joint.name: joint for joint in joints}
        self.learners = {joint.name: JointProfileLearner(joint) for joint in joints}
        self.tracker = MotionTracker(
            tuple(self.joints), moving_speed=moving_speed, settle_time=settle_time,
            min_extent=[MIN_TRACKED_BINS * learner.bin_width for learner in self.learners.values()])
        self.min_samples = min_samples
        self.motions = {name: 0 for name in self.joints}

    def segmentation(self, joint: str) -> Segmentation:
        """The border probabilities of `joint` learned so far."""
        return self.learners[joint].segmentation()

    def add(self, t: float, position: Sequence[float], velocity: Sequence[float],
            force: Sequence[float]) -> list[LearnedMotion]:
        """One joint-state sample; returns what every motion it finished did (counted whether learned or not)."""
        return [self._learn(motion) for motion in self.tracker.add(t, position, velocity, force)]

    def learn(self, motion: TrackedMotion) -> LearnedMotion:
        """Count a finished motion and learn from it (what `add` does; cpd_node replays its journal with it)."""
        return self._learn(motion)

    def _learn(self, motion: TrackedMotion) -> LearnedMotion:
        joint = self.joints[motion.joint]
        learner = self.learners[motion.joint]
        self.motions[motion.joint] += 1
        count = len(motion.t)
        if not learned_from(learner.bin_width, motion.extent):
            return LearnedMotion(joint.name, count, False, 0, f'moved only {motion.extent:.4g}',
                                 learner.segmentation())
        if count < self.min_samples:
            return LearnedMotion(joint.name, count, False, 0, f'{count} samples', learner.segmentation())
        try:
            changes = learner.add_motion(*(np.array(column) for column in
                                           (motion.t, motion.position, motion.velocity, motion.force)))
        except ChangePointError as exc:
            return LearnedMotion(joint.name, count, False, 0, str(exc), learner.segmentation())
        return LearnedMotion(joint.name, count, True, len(changes.change_points), '', learner.segmentation())
