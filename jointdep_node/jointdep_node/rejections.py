"""Refused input, said one way by every node: `<topic>: rejected: <reason>`, counted per kind, summed up at exit.

A node keeps one `Rejections` (as its `rejections` attribute) and hands it every message it cannot
take, with the kind and a reason naming the field. The warning is throttled per topic and kind
(`warn_period` seconds), so a flood of one problem cannot hide another; it is throttled here rather
than by rclpy, whose throttle inspects the caller on every call (too slow for a 1 kHz stream).
`spin_node` writes the counts at exit (`REJECTIONS_AT_EXIT`), which `jointdep explore` reads back
with `read_exit_line`.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from rclpy.node import Node

from jointdep_node.parameters import Spec, positive

__all__ = ['REJECTIONS_AT_EXIT', 'WARN_PERIOD', 'Rejection', 'RejectionKind', 'Rejections', 'read_exit_line']

# What starts the log line of a node's rejected inputs at exit (`jointdep explore` reads it into its record).
REJECTIONS_AT_EXIT = 'rejected inputs at exit: '
# The parameter every node that refuses input declares as `warn_period`.
WARN_PERIOD = Spec(5.0, 'seconds between warnings about rejected inputs of one kind on one topic', positive)


class RejectionKind(Enum):
    """Why a message was refused; nodes count rejections per kind."""

    OVERSIZED = 'oversized'                # more elements than any sane message has
    EMPTY = 'empty'                        # no names, no positions, no bins
    LENGTH_MISMATCH = 'length_mismatch'    # names, positions, velocities, efforts differ in length
    MALFORMED_NAME = 'malformed_name'      # empty, blank or over-long joint name
    DUPLICATE_NAME = 'duplicate_name'      # a joint named twice
    UNKNOWN_NAME = 'unknown_name'          # a joint the world does not have
    MISSING_NAME = 'missing_name'          # a joint of the world without a position
    NON_FINITE = 'non_finite'              # NaN or infinity
    OUT_OF_RANGE = 'out_of_range'          # |value| beyond a sane bound (an overflow, a corrupt value)
    OUTSIDE_LIMITS = 'outside_limits'      # a position beyond the joint's limits by more than the tolerance
    WRONG_BINS = 'wrong_bins'              # a segmentation whose grid is not the world's for that joint
    BAD_PROBABILITY = 'bad_probability'    # a probability outside [0, 1] (or [0, 0.5) for p_wrong)
    BAD_STAMP = 'bad_stamp'                # a stamp that is not a time (negative, nanosec >= 1e9)
    FUTURE_STAMP = 'future_stamp'          # a sample stamped far ahead of its stream
    OUT_OF_ORDER = 'out_of_order'          # a sample stamped before the last one of its stream
    OTHER_EXPLORATION = 'other_exploration'  # an observation of another exploration than the node's
    CLEARED = 'cleared'                    # an observation a reset of the log has cleared
    UNUSABLE = 'unusable'                  # well formed, but the node's model cannot use it (a robot, a trajectory)


_KIND_VALUES = frozenset(kind.value for kind in RejectionKind)


@dataclass(frozen=True)
class Rejection:
    """A refused message: the kind (for counting) and a one-line reason naming the field."""

    kind: RejectionKind
    reason: str

    def __str__(self) -> str:
        """`kind: reason`, the text of a warning."""
        return f'{self.kind.value}: {self.reason}'


class Rejections:
    """A node's refused inputs: counted per kind, each warned about at most every `period()` s per topic and kind."""

    def __init__(self, warn: Callable[[str], object], period: Callable[[], float]) -> None:
        self._warn = warn
        self._period = period
        self._counts: Counter[RejectionKind] = Counter()
        self._warned: dict[tuple[str, RejectionKind], float] = {}

    @classmethod
    def of(cls, node: Node) -> Rejections:
        """Warnings on `node`'s logger, throttled by its `warn_period` parameter (declare it from WARN_PERIOD)."""
        return cls(node.get_logger().warning, lambda: float(node.get_parameter('warn_period').value))

    def reject(self, topic: str, rejection: Rejection) -> None:
        """Count `rejection` of a message on `topic`; warn `<topic>: rejected: <reason>; so far: <counts>` if due."""
        self._counts[rejection.kind] += 1
        now = time.monotonic()
        key = (topic, rejection.kind)
        if now - self._warned.get(key, -math.inf) >= self._period():
            self._warned[key] = now
            self._warn(f'{topic}: rejected: {rejection.reason}; so far: {self.summary()}')

    def __getitem__(self, kind: RejectionKind) -> int:
        """How many rejections of `kind` so far."""
        return self._counts[kind]

    @property
    def total(self) -> int:
        """How many rejections of any kind so far."""
        return sum(self._counts.values())

    def summary(self) -> str:
        """`kind n, kind n` in the enum's order, kinds never seen left out."""
        return ', '.join(f'{kind.value} {self._counts[kind]}' for kind in RejectionKind if self._counts[kind])

    def exit_line(self) -> str | None:
        """The line a node writes at exit (`rejected inputs at exit: kind n, ...`), None if it refused nothing."""
        return REJECTIONS_AT_EXIT + self.summary() if self.total else None


def read_exit_line(line: str) -> dict[str, int] | None:
    """kind -> count of a log line holding an `exit_line()`, None for any other line; unreadable parts left out."""
    _, marker, summary = line.partition(REJECTIONS_AT_EXIT)
    if not marker:
        return None
    counts: dict[str, int] = {}
    for part in summary.split(','):
        kind, _, number = part.strip().rpartition(' ')
        if kind in _KIND_VALUES and number.isdigit():
            counts[kind] = int(number)
    return counts
