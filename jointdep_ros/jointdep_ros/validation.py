"""Checks of incoming messages: cleaned values or one Rejection (kind + one-line reason naming the field).

Every function here is pure: it reads a message (and fixed rules built once from the world) and
keeps no node state, so cpd_node, belief_node, maxce_node, oracle_node and human_mover check their
input the same way. A node hands each Rejection to its `jointdep_node.rejections.Rejections`, which
counts it and logs one throttled warning; nothing here logs, and nothing looks at an element of a
message before its length has been checked against a bound, so an oversized message costs as much
as a small one.

`StreamClock` orders the samples of one sensor stream by their stamps, judging each against the
stream's recent ones: it drops a single sample stamped far ahead of them or slightly in the past,
and starts a new stream when the clock has really jumped (a simulator restart, a looping bag),
instead of dropping every later sample.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jointdep_core.observations import Observation, ObservationError
from jointdep_core.segments import Segmentation, SegmentationError, bin_count
from jointdep_core.world_types import World
from jointdep_node.rejections import Rejection, RejectionKind

__all__ = ['DEFAULT_LEAP', 'DEFAULT_MAX_BINS', 'DEFAULT_MAX_NAMES', 'DEFAULT_MAX_WRENCH', 'DEFAULT_POSITION_BOUND',
           'DEFAULT_VALUE_BOUND', 'JointRules', 'JointStateSample', 'NearLimits', 'Rejection', 'RejectionKind',
           'StampVerdict', 'StreamClock', 'UnknownNames', 'WrenchSample', 'stamp_seconds',
           'validate_joint_name', 'validate_joint_state', 'validate_observation', 'validate_segmentation',
           'validate_wrench']

# More joint names than this in one JointState is not a robot (a PR2 publishes about 50).
DEFAULT_MAX_NAMES = 1000
# More bins than this in one segmentation is not a joint (1 degree bins of a 100-turn joint: 36,000).
DEFAULT_MAX_BINS = 100_000
# |position| beyond this [rad | m] is a corrupt value even for a joint without known limits.
DEFAULT_POSITION_BOUND = 1.0e3
# |velocity| and |effort| beyond this [rad/s | m/s | N | N m] is a corrupt value.
DEFAULT_VALUE_BOUND = 1.0e6
# |force| [N] and |torque| [N m] beyond this is not a wrist F/T sensor reading but an overflow.
DEFAULT_MAX_WRENCH = 1.0e6
# How far outside its limits [rad | m] a joint position may lie and still be taken (then clipped).
DEFAULT_LIMIT_TOLERANCE = 0.05
# Longest joint name taken; a longer one is malformed.
MAX_NAME_LENGTH = 256
# A stamp more than this [s] after the last one of its stream is taken only once the stream goes on from it
# (StreamClock): a single stamp far ahead is an outlier, not the new clock.
DEFAULT_LEAP = 1.0
# ... unless the stream's own recent gaps are longer: then this many times the longest of them.
LEAP_FACTOR = 10.0
# How many of the stream's last gaps between accepted samples judge its leap.
GAP_HISTORY = 100


class UnknownNames(Enum):
    """What a JointState validator does with names outside the known set."""

    IGNORE = 'ignore'    # drop them from the cleaned sample (a robot publishes its arm joints too)
    REJECT = 'reject'    # refuse the whole message


class NearLimits(Enum):
    """What a JointState validator does with a position outside its limits by less than the tolerance."""

    CLIP = 'clip'    # clip it into the limits (a position the world model will use)
    KEEP = 'keep'    # take it as reported (a measured position, whose neighbours are consistent with it)


@dataclass(frozen=True)
class JointRules:
    """What a node knows about the joints: their names (None = any) and limits, and the sanity bounds."""

    known: frozenset[str] | None = None
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    tolerance: float = DEFAULT_LIMIT_TOLERANCE
    max_names: int = DEFAULT_MAX_NAMES
    position_bound: float = DEFAULT_POSITION_BOUND
    value_bound: float = DEFAULT_VALUE_BOUND
    unknown: UnknownNames = UnknownNames.IGNORE
    near_limits: NearLimits = NearLimits.CLIP

    @classmethod
    def from_world(cls, world: World, **settings: Any) -> JointRules:
        """The world's joint names and limits; `settings` override the other fields."""
        return cls(known=frozenset(world.names),
                   limits={joint.name: (joint.lower, joint.upper) for joint in world.joints}, **settings)


@dataclass(frozen=True)
class JointStateSample:
    """A checked JointState: the known joints in message order, positions within their limits (see NearLimits)."""

    stamp: float
    names: tuple[str, ...]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64] | None
    efforts: NDArray[np.float64] | None
    ignored: tuple[str, ...] = ()

    def as_dict(self) -> dict[str, float]:
        """name -> position."""
        return dict(zip(self.names, self.positions.tolist()))


@dataclass(frozen=True)
class WrenchSample:
    """A checked WrenchStamped: force [N] and torque [N m] as 3-vectors."""

    stamp: float
    frame_id: str
    force: NDArray[np.float64]
    torque: NDArray[np.float64]


def stamp_seconds(stamp: Any, topic_field: str = 'header.stamp') -> float | Rejection:
    """A builtin_interfaces/Time as seconds, or BAD_STAMP for a negative time or nanosec >= 1e9."""
    sec, nanosec = int(stamp.sec), int(stamp.nanosec)
    if sec < 0 or not 0 <= nanosec < 1_000_000_000:
        return Rejection(RejectionKind.BAD_STAMP, f'{topic_field} sec={sec} nanosec={nanosec} is not a time')
    return sec + nanosec * 1e-9


def validate_joint_name(name: Any, known: Collection[str] | None, topic_field: str = 'joint') -> str | Rejection:
    """A joint name that is a non-blank string of sane length and, with `known`, one of those."""
    if not isinstance(name, str) or not name.strip() or len(name) > MAX_NAME_LENGTH or name != name.strip():
        shown = repr(name) if not isinstance(name, str) or len(name) <= 40 else repr(name[:40] + '...')
        return Rejection(RejectionKind.MALFORMED_NAME, f'{topic_field} {shown} is not a joint name')
    if known is not None and name not in known:
        return Rejection(RejectionKind.UNKNOWN_NAME,
                         f"{topic_field} '{name}' is not a joint of this world (known: {', '.join(sorted(known))})")
    return name


def _as_array(values: Any) -> NDArray[np.float64]:
    """A float64 array of a message's float sequence (array.array, list or numpy) without a copy if possible."""
    return np.asarray(values, dtype=np.float64)


def _first_bad(values: NDArray[np.float64], bound: float, label: Callable[[int], str]) -> Rejection | None:
    """NON_FINITE or OUT_OF_RANGE for the first offending element of `values` (found vectorised), named by `label`."""
    finite = np.isfinite(values)
    if not finite.all():
        index = int(np.flatnonzero(~finite)[0])
        return Rejection(RejectionKind.NON_FINITE, f'{label(index)} is {values[index]}, not a finite number')
    large = np.abs(values) > bound
    if large.any():
        index = int(np.flatnonzero(large)[0])
        return Rejection(RejectionKind.OUT_OF_RANGE, f'{label(index)} is {values[index]:.6g}, beyond +-{bound:g}')
    return None


def _element(topic_field: str, names: Sequence[str]) -> Callable[[int], str]:
    """Labels `field[i] (name)` of the elements of an array field."""
    return lambda index: f'{topic_field}[{index}] ({names[index]})'


def _names(names: Sequence[Any], topic_field: str) -> Rejection | None:
    """MALFORMED_NAME or DUPLICATE_NAME for the first bad name (the caller has bounded the length)."""
    seen: set[str] = set()
    for index, name in enumerate(names):
        checked = validate_joint_name(name, None, f'{topic_field}[{index}]')
        if isinstance(checked, Rejection):
            return checked
        if name in seen:
            return Rejection(RejectionKind.DUPLICATE_NAME, f"{topic_field}[{index}] '{name}' appears twice")
        seen.add(name)
    return None


def _within_limits(names: Sequence[str], positions: NDArray[np.float64], rules: JointRules,
                   topic_field: str) -> NDArray[np.float64] | Rejection:
    """Positions clipped into the limits (or kept, as `rules.near_limits` says), or OUTSIDE_LIMITS if one
    lies beyond them by more than the tolerance."""
    limits, tolerance = rules.limits, rules.tolerance
    if not limits:
        return positions
    lower = np.array([limits.get(n, (-math.inf, math.inf))[0] for n in names], dtype=np.float64)
    upper = np.array([limits.get(n, (-math.inf, math.inf))[1] for n in names], dtype=np.float64)
    outside = (positions < lower - tolerance) | (positions > upper + tolerance)
    if outside.any():
        index = int(np.flatnonzero(outside)[0])
        return Rejection(RejectionKind.OUTSIDE_LIMITS,
                         f'{topic_field}[{index}] ({names[index]}) is {positions[index]:.6g}, outside its limits '
                         f'[{lower[index]:g}, {upper[index]:g}] by more than {tolerance:g}')
    return np.clip(positions, lower, upper) if rules.near_limits is NearLimits.CLIP else positions


def validate_joint_state(msg: Any, rules: JointRules = JointRules()) -> JointStateSample | Rejection:
    """Check a sensor_msgs/JointState against `rules`; the cleaned sample or the first problem found.

    Lengths first (oversized, empty, mismatched), then names (malformed, duplicated, unknown), then the
    values of the known joints (non-finite, beyond the sanity bounds, outside the limits by more than
    the tolerance; within it they are clipped). Empty velocity and effort arrays are allowed (the
    sample then has None), as in ROS; non-empty ones must match the names.
    """
    stamp = stamp_seconds(msg.header.stamp)
    if isinstance(stamp, Rejection):
        return stamp
    count = len(msg.name)
    lengths = {'position': len(msg.position), 'velocity': len(msg.velocity), 'effort': len(msg.effort)}
    largest = max(count, *lengths.values())
    if largest > rules.max_names:
        return Rejection(RejectionKind.OVERSIZED,
                         f'{largest} entries in name/position/velocity/effort, more than {rules.max_names}')
    if count == 0:
        return Rejection(RejectionKind.EMPTY, 'name is empty: a joint state names no joint')
    if lengths['position'] != count:
        return Rejection(RejectionKind.LENGTH_MISMATCH,
                         f'{count} names but {lengths["position"]} positions')
    for key in ('velocity', 'effort'):
        if lengths[key] not in (0, count):
            return Rejection(RejectionKind.LENGTH_MISMATCH, f'{count} names but {lengths[key]} {key} values')
    names = list(msg.name)
    problem = _names(names, 'name')
    if problem is not None:
        return problem
    keep: list[int] = list(range(count))
    ignored: tuple[str, ...] = ()
    if rules.known is not None:
        known = rules.known
        keep = [index for index, name in enumerate(names) if name in known]
        if len(keep) != count:
            ignored = tuple(name for name in names if name not in known)
            if rules.unknown is UnknownNames.REJECT or not keep:
                return Rejection(RejectionKind.UNKNOWN_NAME,
                                 f"name '{ignored[0]}' is not a joint of this world"
                                 + (' (and no known joint is named)' if not keep else ''))
    kept_names = tuple(names[index] for index in keep)
    selection = np.asarray(keep, dtype=np.intp)
    positions = _as_array(msg.position)[selection]
    problem = _first_bad(positions, rules.position_bound, _element('position', kept_names))
    if problem is not None:
        return problem
    arrays: dict[str, NDArray[np.float64] | None] = {}
    for key, values in (('velocity', msg.velocity), ('effort', msg.effort)):
        if lengths[key] == 0:
            arrays[key] = None
            continue
        selected = _as_array(values)[selection]
        problem = _first_bad(selected, rules.value_bound, _element(key, kept_names))
        if problem is not None:
            return problem
        arrays[key] = selected
    clipped = _within_limits(kept_names, positions, rules, 'position')
    if isinstance(clipped, Rejection):
        return clipped
    return JointStateSample(stamp, kept_names, clipped, arrays['velocity'], arrays['effort'], ignored)


def _component(topic_field: str) -> Callable[[int], str]:
    """Labels `field.x`, `field.y`, `field.z` of a Vector3 field."""
    return lambda index: f'{topic_field}.{"xyz"[index]}'


def validate_wrench(msg: Any, *, max_force: float = DEFAULT_MAX_WRENCH,
                    max_torque: float = DEFAULT_MAX_WRENCH) -> WrenchSample | Rejection:
    """Check a geometry_msgs/WrenchStamped: every component finite and within +-max_force / +-max_torque."""
    stamp = stamp_seconds(msg.header.stamp)
    if isinstance(stamp, Rejection):
        return stamp
    vectors = {'force': msg.wrench.force, 'torque': msg.wrench.torque}
    values: dict[str, NDArray[np.float64]] = {}
    for part, bound in (('force', max_force), ('torque', max_torque)):
        vector = vectors[part]
        components = np.array([vector.x, vector.y, vector.z], dtype=np.float64)
        problem = _first_bad(components, bound, _component(f'wrench.{part}'))
        if problem is not None:
            return problem
        values[part] = components
    return WrenchSample(stamp, str(msg.header.frame_id), values['force'], values['torque'])


def validate_observation(msg: Any, rules: JointRules = JointRules()) -> Observation | Rejection:
    """Check a jointdep_msgs/LockingObservation and make it a core Observation.

    The observed joint must be known; names and positions must agree in length, name each joint
    once, and (with known joints) name exactly the known joints; positions must be finite and within
    the limits up to the tolerance (clipped within it); p_wrong must lie in [0, 0.5).
    """
    joint = validate_joint_name(msg.joint, rules.known, 'joint')
    if isinstance(joint, Rejection):
        return joint
    count = len(msg.names)
    if max(count, len(msg.positions)) > rules.max_names:
        return Rejection(RejectionKind.OVERSIZED,
                         f'{max(count, len(msg.positions))} entries in names/positions, more than {rules.max_names}')
    if count == 0:
        return Rejection(RejectionKind.EMPTY, f"names is empty: the observation of '{joint}' has no configuration")
    if len(msg.positions) != count:
        return Rejection(RejectionKind.LENGTH_MISMATCH, f"observation of '{joint}': {count} names but "
                                                        f'{len(msg.positions)} positions')
    names = list(msg.names)
    problem = _names(names, 'names')
    if problem is not None:
        return problem
    if joint not in names:
        return Rejection(RejectionKind.MISSING_NAME, f"observation of '{joint}': names lacks '{joint}' itself")
    if rules.known is not None:
        known = rules.known
        unknown = [name for name in names if name not in known]
        if unknown:
            return Rejection(RejectionKind.UNKNOWN_NAME, f"names: '{unknown[0]}' is not a joint of this world")
        if count != len(known):
            missing = sorted(known - set(names))
            return Rejection(RejectionKind.MISSING_NAME,
                             f"observation of '{joint}': names lacks {', '.join(missing)}")
    positions = _as_array(msg.positions)
    problem = _first_bad(positions, rules.position_bound, _element('positions', names))
    if problem is not None:
        return problem
    clipped = _within_limits(names, positions, rules, 'positions')
    if isinstance(clipped, Rejection):
        return clipped
    p_wrong = float(msg.p_wrong)
    if not 0.0 <= p_wrong < 0.5:
        return Rejection(RejectionKind.BAD_PROBABILITY, f'p_wrong is {p_wrong}, outside [0, 0.5)')
    try:
        return Observation(int(msg.step), joint, bool(msg.locked), dict(zip(names, clipped.tolist())),
                           str(msg.source), str(msg.exploration), p_wrong, int(msg.index))
    except ObservationError as exc:  # every field was checked above; kept so a new rule cannot crash a node
        return Rejection(RejectionKind.OUT_OF_RANGE, f"observation of '{joint}': {exc}")


def validate_segmentation(msg: Any, bins: Mapping[str, int] | None = None, *,
                          max_bins: int = DEFAULT_MAX_BINS) -> Segmentation | Rejection:
    """Check a jointdep_msgs/JointSegmentation and make it a core Segmentation.

    With `bins` (joint -> the number of bins the world's joint has, e.g. from the belief's own
    segmentations) the joint must be one of them with exactly that many bins. Border probabilities
    must be finite and within [0, 1].
    """
    joint = validate_joint_name(msg.joint, None if bins is None else bins.keys(), 'joint')
    if isinstance(joint, Rejection):
        return joint
    count = len(msg.border_probability)
    if count > max_bins:
        return Rejection(RejectionKind.OVERSIZED, f"segmentation of '{joint}': {count} bins, more than {max_bins}")
    if count == 0:
        return Rejection(RejectionKind.EMPTY, f"segmentation of '{joint}': border_probability is empty")
    grid = np.array([msg.lower, msg.upper, msg.bin_width], dtype=np.float64)
    if not np.isfinite(grid).all() or msg.upper <= msg.lower or msg.bin_width <= 0.0:
        return Rejection(RejectionKind.WRONG_BINS,
                         f"segmentation of '{joint}': lower={msg.lower}, upper={msg.upper}, "
                         f'bin_width={msg.bin_width} is not a grid (need finite lower < upper, bin_width > 0)')
    if (msg.upper - msg.lower) / msg.bin_width > max_bins:
        return Rejection(RejectionKind.OVERSIZED,
                         f"segmentation of '{joint}': bin_width={msg.bin_width} gives more than {max_bins} bins")
    implied = bin_count(float(msg.lower), float(msg.upper), float(msg.bin_width))
    if count != implied:
        return Rejection(RejectionKind.WRONG_BINS, f"segmentation of '{joint}': {count} border probabilities, "
                                                   f'but lower, upper and bin_width make {implied} bins')
    if bins is not None and count != bins[joint]:
        return Rejection(RejectionKind.WRONG_BINS,
                         f"segmentation of '{joint}': {count} bins, but this world's '{joint}' has {bins[joint]}")
    probabilities = _as_array(msg.border_probability)
    bad = ~np.isfinite(probabilities) | (probabilities < 0.0) | (probabilities > 1.0)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        return Rejection(RejectionKind.BAD_PROBABILITY,
                         f"segmentation of '{joint}': border_probability[{index}] is {probabilities[index]}, "
                         'outside [0, 1]')
    try:
        return Segmentation(joint, float(msg.lower), float(msg.upper), float(msg.bin_width), probabilities.copy(),
                            int(msg.samples))
    except SegmentationError as exc:  # every field was checked above; kept so a new rule cannot crash a node
        return Rejection(RejectionKind.WRONG_BINS, str(exc))


class StampVerdict(Enum):
    """What StreamClock.check decided about a sample it takes."""

    ACCEPTED = 'accepted'        # the next sample of the current stream
    NEW_STREAM = 'new_stream'    # the first sample of a new stream: reset buffers built on the old one


class StreamClock:
    """Orders one stream's samples by stamp, judging each stamp against the stream's recent ones.

    A sample is accepted at once when its stamp is after the last accepted one (or equal, with
    `allow_equal`) by at most the stream's leap: `leap` seconds, or LEAP_FACTOR times the longest of
    the last GAP_HISTORY gaps between accepted samples if that is more (a slow stream may have long
    gaps). Any other sample is dropped (FUTURE_STAMP, OUT_OF_ORDER) unless `confirm` of them in a row
    form a stream of their own (increasing, each within `horizon` of the previous). So a single
    sample stamped far ahead is an outlier and the stream it left goes on; a stream that really
    leaps ahead (a publisher paused) is followed after `confirm` samples, in the same stream if the
    leap is at most `horizon`, else as a new one; and a clock that jumps back (restart, looping bag,
    a first sample that was the stray one) starts a new stream with the last of them.
    """

    def __init__(self, *, horizon: float = 5.0, confirm: int = 3, allow_equal: bool = False,
                 leap: float = DEFAULT_LEAP, topic_field: str = 'header.stamp') -> None:
        if not math.isfinite(horizon) or horizon <= 0.0:
            raise ValueError(f'horizon: expected a positive number of seconds, got {horizon!r}')
        if not math.isfinite(leap) or leap <= 0.0:
            raise ValueError(f'leap: expected a positive number of seconds, got {leap!r}')
        if isinstance(confirm, bool) or not isinstance(confirm, int) or confirm < 1:
            raise ValueError(f'confirm: expected an integer >= 1, got {confirm!r}')
        self.horizon = float(horizon)
        self.leap = float(leap)
        self.confirm = confirm
        self.allow_equal = allow_equal
        self.topic_field = topic_field
        self.last: float | None = None
        self.streams = 0
        self._candidate: list[float] = []
        self._gaps: deque[float] = deque(maxlen=GAP_HISTORY)

    def reset(self) -> None:
        """Forget the stream: the next sample starts a new one."""
        self.last = None
        self._candidate.clear()
        self._gaps.clear()

    def stream_leap(self) -> float:
        """How far [s] a stamp may lie after the last one and be taken at once: judged by the stream's own gaps."""
        return max(self.leap, LEAP_FACTOR * max(self._gaps, default=0.0))

    def _later(self, previous: float, stamp: float) -> bool:
        return stamp >= previous if self.allow_equal else stamp > previous

    def check(self, stamp: float) -> StampVerdict | Rejection:
        """ACCEPTED, NEW_STREAM, or the Rejection of a dropped sample (FUTURE_STAMP, OUT_OF_ORDER, BAD_STAMP)."""
        if not math.isfinite(stamp) or stamp < 0.0:
            return Rejection(RejectionKind.BAD_STAMP, f'{self.topic_field} {stamp} is not a time')
        if self.last is None:
            return self._start(stamp)
        leap = self.stream_leap()
        if self._later(self.last, stamp) and stamp - self.last <= leap:
            self._gaps.append(stamp - self.last)
            self.last = stamp
            self._candidate.clear()
            return StampVerdict.ACCEPTED
        previous = self._candidate[-1] if self._candidate else None
        if previous is not None and self._later(previous, stamp) and stamp - previous <= self.horizon:
            self._candidate.append(stamp)
        else:
            self._candidate = [stamp]
        if len(self._candidate) >= self.confirm:
            return self._confirmed(self.last)
        if stamp > self.last:
            return Rejection(RejectionKind.FUTURE_STAMP,
                             f'{self.topic_field} {stamp:.6f} is {stamp - self.last:.3f} s after the last sample '
                             f'({self.last:.6f}), more than the horizon of its stream ({leap:g} s, from its recent '
                             'gaps)')
        return Rejection(RejectionKind.OUT_OF_ORDER,
                         f'{self.topic_field} {stamp:.6f} is not after the last sample ({self.last:.6f})')

    def _confirmed(self, last: float) -> StampVerdict:
        """`confirm` samples after `last` continue one another: the stream leapt ahead (within the horizon: the
        same stream, its gaps kept), or its clock jumped and a new stream starts."""
        candidates = list(self._candidate)
        if not (self._later(last, candidates[0]) and candidates[-1] - last <= self.horizon):
            return self._start(candidates[-1])
        self._gaps.extend(b - a for a, b in zip(candidates, candidates[1:]))
        self.last = candidates[-1]
        self._candidate.clear()
        return StampVerdict.ACCEPTED

    def _start(self, stamp: float) -> StampVerdict:
        self.last = stamp
        self._candidate.clear()
        self._gaps.clear()
        self.streams += 1
        return StampVerdict.ACCEPTED if self.streams == 1 else StampVerdict.NEW_STREAM

    def run(self, stamps: Iterable[float]) -> list[StampVerdict | Rejection]:
        """`check` every stamp in turn (for tests and batch tools)."""
        return [self.check(stamp) for stamp in stamps]
