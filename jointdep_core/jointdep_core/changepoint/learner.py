"""A joint's border profile learned motion by motion: what cpd_node and the batch experiment both run."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from jointdep_core.belief import BASELINE_BORDER_PROBABILITY, PRISMATIC_BIN_WIDTH, REVOLUTE_BIN_WIDTH
from jointdep_core.changepoint.bayesian import NormalGammaPrior
from jointdep_core.changepoint.errors import ChangePointError
from jointdep_core.changepoint.joint_space import SegmentationBuilder
from jointdep_core.changepoint.motion import MotionChanges, detect_motion
from jointdep_core.segments import Segmentation
from jointdep_core.world_types import Joint

# Expected segment length of the detector, in bin traversals (1 degree / 5 mm bins): a mechanism
# has a handful of key points over its range.
EXPECTED_BINS_PER_SEGMENT = 30.0
# Bins this close to the start of a motion are not merged: a border there has too little of the motion
# on one side to be seen, and the controller still settles after its ramp, so a short motion starting
# next to a known border would dilute it.
EDGE_BINS = 3
# At its end a motion is cut after its last sample at END_FRACTION of the median speed or faster: the
# deceleration begins there and its inertia would show as a border. Past that cut one bin suffices, and
# a window edge next to a limit is then learned from the motions that end at the limit too (with three
# bins and no cut, 9.35 of 10 ten-bolt chain joints correct at 30 actions; with them, 9.70).
END_FRACTION = 0.98
END_EDGE_BINS = 1
# Relative noise floor of the detector (see JointProfileLearner).
NOISE_FLOOR = 0.1
# Samples slower than this share of a motion's median speed are left out: while the arm's controller ramps
# the speed up or down, and while it settles after the ramp, the applied force is mostly inertia (at 0.5,
# eleven false borders in five motions of a bolt that start and stop mid-range, at 0.9 four). A window edge
# within about 6 degrees of a limit, which every motion to or from that limit starts or ends in, is then
# learned from motions that cross it only.
STEADY_FRACTION = 0.9


def default_bin_width(joint: Joint) -> float:
    """The belief's bin width for this kind of joint (1 degree or 5 mm)."""
    return REVOLUTE_BIN_WIDTH if joint.type == 'revolute' else PRISMATIC_BIN_WIDTH


class JointProfileLearner:
    """Eq. 10 + Bayesian detection per bin traversal of every motion of one joint, merged by eq. 7."""

    def __init__(self, joint: Joint, *, bin_width: float | None = None,
                 prior: float = BASELINE_BORDER_PROBABILITY, mass: float = 0.0, min_speed: float = 1e-3,
                 expected_length: float = EXPECTED_BINS_PER_SEGMENT,
                 detector_prior: NormalGammaPrior | None = None, steady_fraction: float = STEADY_FRACTION,
                 noise_floor: float = NOISE_FLOOR) -> None:
        """Untraversed bins keep `prior`; the detector settings are those of `detect_motion`.

        Samples slower than `steady_fraction` times the motion's median speed (starting and stopping)
        are left out, and those after the deceleration began (END_FRACTION): there the applied force is
        mostly inertia, which would show as borders at the ends (STEADY_FRACTION).
        `noise_floor` (relative to the typical resistance): averaged per bin, the friction is almost
        noise-free and a drift of a few percent would count as a change; key points change it several-fold.
        """
        if not 0.0 <= steady_fraction < 1.0:
            raise ChangePointError(f'steady_fraction must lie in [0, 1), got {steady_fraction}')
        self._steady_fraction, self._noise_floor = steady_fraction, noise_floor
        self.joint = joint
        self.bin_width = default_bin_width(joint) if bin_width is None else bin_width
        self._builder = SegmentationBuilder(joint.name, joint.lower, joint.upper, bin_width=self.bin_width,
                                            prior=prior)
        self._mass, self._min_speed = mass, min_speed
        self._expected_length, self._detector_prior = expected_length, detector_prior
        self.motions = 0

    def add_motion(self, t: NDArray[np.float64], position: NDArray[np.float64], velocity: NDArray[np.float64],
                   force: NDArray[np.float64]) -> MotionChanges:
        """Detect the change points of one motion and merge them into the profile; raises ProfileError."""
        speed = np.abs(np.asarray(velocity, dtype=np.float64))
        moving = speed[np.isfinite(speed) & (speed >= self._min_speed)]
        if moving.size:
            median = float(np.median(moving))
            keep = ~(speed < self._steady_fraction * median)  # NaN rows stay for counting
            keep[np.flatnonzero(speed >= END_FRACTION * median)[-1] + 1:] = False
            t, position, velocity, force = (np.asarray(c, dtype=np.float64)[keep]
                                            for c in (t, position, velocity, force))
        changes = detect_motion(t, position, velocity, force, bins=(self.joint.lower, self.bin_width),
                                mass=self._mass, min_speed=self._min_speed,
                                expected_length=self._expected_length, prior=self._detector_prior,
                                noise_floor=self._noise_floor)
        inner = slice(EDGE_BINS, max(EDGE_BINS, changes.position.shape[0] - END_EDGE_BINS))
        self._builder.add_motion(changes.position[inner], changes.change_probability[inner])
        self.motions += 1
        return changes

    def segmentation(self) -> Segmentation:
        """The border probabilities learned so far."""
        return self._builder.segmentation()
