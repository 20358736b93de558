"""Per-bin segment-border probabilities of one joint (paper eq. 7), the `SEG.json` entry format."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from jointdep_core.errors import JointdepError


# A bin more likely than this to hold a border splits a joint's range into believed segments; a target
# inside such a bin is on an unknown side of that border at the model's resolution.
AMBIGUOUS_BORDER = 0.5


class SegmentationError(JointdepError):
    """A segmentation is inconsistent (bins, probabilities outside [0, 1], NaN)."""


@dataclass(frozen=True)
class Segmentation:
    """Border probability b[q] of every bin q of one joint; bin q covers lower + [q, q+1) * bin_width."""

    joint: str
    lower: float
    upper: float
    bin_width: float
    border_probability: NDArray[np.float64]
    samples: int = 0

    def __post_init__(self) -> None:
        """Check bins and probabilities so that every consumer can trust them."""
        for name in ('lower', 'upper', 'bin_width'):
            if not math.isfinite(getattr(self, name)):
                raise SegmentationError(f'segmentation of {self.joint}: {name} is not finite')
        if self.upper <= self.lower or self.bin_width <= 0.0:
            raise SegmentationError(
                f'segmentation of {self.joint}: need lower < upper and bin_width > 0, got '
                f'lower={self.lower}, upper={self.upper}, bin_width={self.bin_width}')
        probs = np.asarray(self.border_probability, dtype=np.float64)
        expected = bin_count(self.lower, self.upper, self.bin_width)
        if probs.shape != (expected,):
            raise SegmentationError(
                f'segmentation of {self.joint}: {probs.shape[0] if probs.ndim == 1 else probs.shape} '
                f'border probabilities for {expected} bins')
        if not np.all(np.isfinite(probs)) or np.any(probs < 0.0) or np.any(probs > 1.0):
            raise SegmentationError(f'segmentation of {self.joint}: border probabilities must lie in [0, 1]')
        object.__setattr__(self, 'border_probability', probs)

    @classmethod
    def constant(cls, joint: str, lower: float, upper: float, bin_width: float,
                 probability: float) -> Segmentation:
        """The no-change-point baseline: the same border probability in every bin."""
        count = bin_count(lower, upper, bin_width)
        return cls(joint, lower, upper, bin_width, np.full(count, probability))

    @property
    def bins(self) -> int:
        """Number of bins."""
        return int(self.border_probability.shape[0])

    def same_borders(self, other: Segmentation) -> bool:
        """Whether `other` has the same joint, bins and border probabilities (the samples aside)."""
        return ((self.joint, self.lower, self.upper, self.bin_width) ==
                (other.joint, other.lower, other.upper, other.bin_width)
                and np.array_equal(self.border_probability, other.border_probability))

    def bin_of(self, positions: NDArray[np.float64] | float) -> NDArray[np.intp]:
        """Index of the bin holding each position, clipped to the joint's range."""
        index = np.floor((np.asarray(positions, dtype=np.float64) - self.lower) / self.bin_width)
        return np.clip(index, 0, self.bins - 1).astype(np.intp)

    def spans(self) -> list[tuple[int, int]]:
        """(first, last) bin of every believed segment, in order: bins more likely than AMBIGUOUS_BORDER to
        hold a border end one."""
        border = np.flatnonzero(self.border_probability > AMBIGUOUS_BORDER)
        edges = np.concatenate([[-1], border[border < self.bins - 1], [self.bins - 1]])
        return [(int(start) + 1, int(end)) for start, end in zip(edges[:-1], edges[1:])]

    def to_dict(self) -> dict[str, Any]:
        """The `SEG.json` entry of this joint."""
        return {'lower': self.lower, 'upper': self.upper, 'bin_width': self.bin_width,
                'border_probability': [float(p) for p in self.border_probability],
                'samples': self.samples}

    @classmethod
    def from_dict(cls, joint: str, data: Mapping[str, Any]) -> Segmentation:
        """Parse a `SEG.json` entry; a missing or malformed key raises SegmentationError naming it."""
        try:
            return cls(joint, float(data['lower']), float(data['upper']), float(data['bin_width']),
                       np.asarray(data['border_probability'], dtype=np.float64),
                       int(data.get('samples', 0)))
        except KeyError as exc:
            raise SegmentationError(f'segmentation of {joint}: missing key {exc.args[0]!r}') from exc
        except (TypeError, ValueError) as exc:
            raise SegmentationError(f'segmentation of {joint}: {exc}') from exc


# A remainder of less than this fraction of a bin at the upper limit joins the last bin instead of
# making one of its own (pi over 1-degree bins is 180.0004 bins: 180, not 181 with a sliver).
SLIVER = 0.05


# A change of position of at most this fraction of a bin is no motion: the model cannot tell it from standing,
# and a motion to it reaches its target without the joint having to be free.
STILL_BINS = 0.5


def is_motion(bin_width: float, position: Any, target: Any) -> Any:
    """Whether going from `position` to `target` (floats or arrays) is a motion, more than STILL_BINS bins."""
    return np.abs(np.asarray(target) - np.asarray(position)) > STILL_BINS * bin_width


def bin_count(lower: float, upper: float, bin_width: float) -> int:
    """Number of bins of width `bin_width` covering [lower, upper]; the last may be up to 5 % wider."""
    return max(1, math.ceil((upper - lower) / bin_width - SLIVER))
