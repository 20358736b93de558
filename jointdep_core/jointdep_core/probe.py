"""Locks found by touch: push one joint a little, feel whether it gives, put it back, answer with a confidence.

A probe of joint j at position q0 is a short program of commands (as the Explorer's), carried out by a
driver that has a motion controller and the joint states: the batch runner on the simulation
in-process, oracle_node's probe backend on MoveJoints and /joint_states.

1. `Push`: move j alone towards the side with more room, by `distance` (below the border learning's
   MIN_LEARNED_BINS, so a probe never re-learns borders), slowly (`speed`), while the driver feeds every
   joint state to `ProbePlan.trips`, which stops the push once the force along the joint reaches
   `force_limit` while the joint has not given (a guarded move: the furniture is never pushed harder).
2. The decision (`decide`), from the push's samples only: the share of the commanded distance the
   joint travelled towards the target, `share = max((q - q0) * direction) / distance`, and the peak
   force along the push, `push = max(effort * direction)`. Locked iff share < `free_share`. The
   answer's probability of being wrong grows from the calibrated `p_wrong_floor` (share at least
   `sure_margin` away from `free_share`) linearly to `p_wrong_max` (share at `free_share`), and is at
   least `p_wrong_inconsistent` when the force contradicts the displacement (it did not give but was
   not pushed hard, or it gave only under the full force limit).
3. `Return`: move j back to q0 (tried twice); a joint left farther than `return_tolerance` from q0 is a
   failure, never an answer.
4. `Settle`: wait until every sample of j has been still (slower than the border learning's
   MOVING_SPEED) for `settle_time`, so the border learning has counted the probe's motion before the
   answer goes out.

A probe that cannot finish (the push rejected, timed out or cancelled by someone else, the joint not
back, never still) ends in a `ProbeFailure` with its reason; only a finished probe gives a
`ProbeDecision`.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Generator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from jointdep_core.changepoint.learner import default_bin_width
from jointdep_core.changepoint.stream import MIN_LEARNED_BINS, MOVING_SPEED, SETTLE_TIME
from jointdep_core.errors import JointdepError
from jointdep_core.explorer import MotionOutcome
from jointdep_core.world_types import Joint

__all__ = ['Felt', 'Push', 'ProbeCommand', 'ProbeDecision', 'ProbeError', 'ProbeFailure', 'ProbeFailureKind',
           'ProbePlan', 'ProbeSettings', 'Return', 'Settle', 'Settled', 'Stillness', 'decide', 'plan_probe',
           'probe_program']


class ProbeError(JointdepError):
    """A probe was set up with settings or a joint it cannot use."""


class ProbeFailureKind(enum.Enum):
    """Why a probe gave no answer."""

    REJECTED = 'rejected'            # the push was refused by the controller; nothing moved
    INTERRUPTED = 'interrupted'      # the push timed out or was cancelled by someone else
    NOT_RETURNED = 'not_returned'    # the joint could not be brought back to where it was found
    NOT_STILL = 'not_still'          # the joint did not come to rest afterwards


@dataclass(frozen=True, kw_only=True)
class ProbeSettings:
    """The probe's parameters, SI units; the defaults are calibrated on the Tab. II objects and pr2_cabinet.

    `distance_*` [rad | m] how far to push (must stay below MIN_LEARNED_BINS bins of the joint);
    `speed_*` [rad/s | m/s]; `force_limit_*` [N m | N] the guard; `free_share` of the distance that
    counts as giving; `sure_margin` of share away from `free_share` for full confidence;
    `p_wrong_floor` the calibrated error rate of a clear probe, `p_wrong_max` that of a probe on the
    decision boundary, `p_wrong_inconsistent` the least of one whose force contradicts its
    displacement; `return_tolerance_*` [rad | m] how close to the start the joint must be left;
    `settle_time` [s] of stillness before answering; `motion_timeout` [s] per motion.
    """

    distance_revolute: float = math.radians(1.5)
    distance_prismatic: float = 0.008
    speed_revolute: float = 0.2
    speed_prismatic: float = 0.04
    force_limit_revolute: float = 2.0
    force_limit_prismatic: float = 20.0
    free_share: float = 0.5
    sure_margin: float = 0.3
    p_wrong_floor: float = 0.005
    p_wrong_max: float = 0.45
    p_wrong_inconsistent: float = 0.3
    return_tolerance_revolute: float = math.radians(1.0)
    return_tolerance_prismatic: float = 0.002
    settle_time: float = 2.0 * SETTLE_TIME
    motion_timeout: float = 5.0

    def __post_init__(self) -> None:
        """Reject values the probe cannot work with, naming them."""
        for name in ('distance_revolute', 'distance_prismatic', 'speed_revolute', 'speed_prismatic',
                     'force_limit_revolute', 'force_limit_prismatic', 'sure_margin', 'return_tolerance_revolute',
                     'return_tolerance_prismatic', 'settle_time', 'motion_timeout'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise ProbeError(f'probe setting {name}: need a finite value > 0, got {value!r}')
        if not 0.0 < self.free_share < 1.0:
            raise ProbeError(f'probe setting free_share: need a value in (0, 1), got {self.free_share!r}')
        if not 0.0 <= self.p_wrong_floor <= self.p_wrong_max < 0.5:
            raise ProbeError(f'probe settings p_wrong_floor {self.p_wrong_floor!r} and p_wrong_max '
                             f'{self.p_wrong_max!r}: need 0 <= floor <= max < 0.5')
        if not 0.0 <= self.p_wrong_inconsistent < 0.5:
            raise ProbeError(f'probe setting p_wrong_inconsistent: need a value in [0, 0.5), got '
                             f'{self.p_wrong_inconsistent!r}')


@dataclass(frozen=True)
class ProbePlan:
    """One probe of `joint` from `start`: push to `target` (`direction` +-1) at `speed`, guarded by `force_limit`."""

    joint: str
    start: float
    target: float
    direction: float
    distance: float
    speed: float
    force_limit: float
    return_tolerance: float
    settings: ProbeSettings

    def trips(self, position: float, effort: float) -> bool:
        """Whether the push must stop now: the force limit reached while the joint has not given."""
        share = (position - self.start) * self.direction / self.distance
        return effort * self.direction >= self.force_limit and share < self.settings.free_share


def plan_probe(joint: Joint, position: float, settings: ProbeSettings | None = None) -> ProbePlan:
    """The probe of `joint` at `position`: towards the side with more room; ProbeError if it cannot be probed."""
    s = settings if settings is not None else ProbeSettings()
    revolute = joint.type == 'revolute'
    distance = s.distance_revolute if revolute else s.distance_prismatic
    learned = MIN_LEARNED_BINS * default_bin_width(joint)
    if distance >= learned:
        raise ProbeError(f'{joint.name}: probe distance {distance:.4g} would re-learn its borders (need < '
                         f'{learned:.4g}, MIN_LEARNED_BINS bins)')
    if not math.isfinite(position):
        raise ProbeError(f'{joint.name}: cannot probe at a non-finite position {position!r}')
    start = min(max(float(position), joint.lower), joint.upper)
    direction = 1.0 if joint.upper - start >= start - joint.lower else -1.0
    target = start + direction * distance
    if not joint.lower <= target <= joint.upper:
        raise ProbeError(f'{joint.name}: its range [{joint.lower:g}, {joint.upper:g}] is too short for a probe of '
                         f'{distance:.4g}')
    return ProbePlan(joint.name, start, target, direction, distance,
                     s.speed_revolute if revolute else s.speed_prismatic,
                     s.force_limit_revolute if revolute else s.force_limit_prismatic,
                     s.return_tolerance_revolute if revolute else s.return_tolerance_prismatic, s)


@dataclass(frozen=True)
class ProbeDecision:
    """A finished probe: locked or not, the chance that this is wrong, what it felt and how long it took [s]."""

    joint: str
    locked: bool
    p_wrong: float
    share: float
    push: float
    seconds: float = math.nan

    def describe(self) -> str:
        """One line for a log."""
        return (f'{self.joint}: {"locked" if self.locked else "unlocked"} (p_wrong {self.p_wrong:.3f}; gave '
                f'{100.0 * self.share:.0f} % of the push, peak force {self.push:.3g}; {self.seconds:.2f} s)')


@dataclass(frozen=True)
class ProbeFailure:
    """A probe that gave no answer, and why."""

    joint: str
    kind: ProbeFailureKind
    reason: str

    def describe(self) -> str:
        """The reason as the oracle reports it."""
        return f'probe of {self.joint} {self.kind.value}: {self.reason}'


def decide(plan: ProbePlan, positions: Sequence[float] | NDArray[np.float64],
           efforts: Sequence[float] | NDArray[np.float64]) -> ProbeDecision:
    """Locked or unlocked, with its probability of being wrong, from the push's joint positions and efforts."""
    s = plan.settings
    q = np.asarray(positions, dtype=np.float64)
    f = np.asarray(efforts, dtype=np.float64)
    if q.size == 0:
        raise ProbeError(f'{plan.joint}: no joint state of the push to decide from')
    travel = float(np.max((q - plan.start) * plan.direction))
    share = max(travel, 0.0) / plan.distance
    finite = f[np.isfinite(f)]
    push = float(np.max(finite * plan.direction)) if finite.size else 0.0
    locked = share < s.free_share
    confidence = min(abs(share - s.free_share) / s.sure_margin, 1.0)
    p_wrong = s.p_wrong_floor + (s.p_wrong_max - s.p_wrong_floor) * (1.0 - confidence)
    pushed_hard = push >= plan.force_limit
    if pushed_hard != locked:
        p_wrong = max(p_wrong, s.p_wrong_inconsistent)
    return ProbeDecision(plan.joint, locked, float(p_wrong), share, push)


@dataclass(frozen=True)
class Push:
    """Move `joint` alone to `target` at `speed`, stopping early when `plan.trips`; answered with Felt."""

    plan: ProbePlan

    @property
    def joint(self) -> str:
        """The probed joint."""
        return self.plan.joint


@dataclass(frozen=True)
class Return:
    """Move `joint` back to `target` at `speed` (no guard); answered with Felt."""

    joint: str
    target: float
    speed: float
    timeout: float


@dataclass(frozen=True)
class Settle:
    """Wait until `joint` has been still for `seconds` (at most `timeout`); answered with Settled."""

    joint: str
    seconds: float
    timeout: float


@dataclass(frozen=True, eq=False)
class Felt:
    """A motion's outcome, whether the guard stopped it, its samples of the joint and its start and end time [s]."""

    outcome: MotionOutcome
    guarded: bool
    t: NDArray[np.float64]
    position: NDArray[np.float64]
    effort: NDArray[np.float64]
    final: float
    started: float
    ended: float
    message: str = ''


@dataclass(frozen=True)
class Settled:
    """The joint's position once still (None: not still in time) and the time then [s]."""

    position: float | None
    t: float


ProbeCommand = Push | Return | Settle


def probe_program(plan: ProbePlan) -> Generator[ProbeCommand, object, ProbeDecision | ProbeFailure]:
    """The whole probe (see the module docstring); the generator's return value is the answer."""
    s = plan.settings
    felt = yield Push(plan)
    if not isinstance(felt, Felt):
        raise ProbeError(f'{plan.joint}: Push must be answered with Felt, got {type(felt).__name__}')
    if not felt.outcome.moved:
        return ProbeFailure(plan.joint, ProbeFailureKind.REJECTED,
                            f'the push was {felt.outcome.name.lower()} ({felt.message or "no reason given"})')
    interrupted = felt.outcome in (MotionOutcome.TIMED_OUT, MotionOutcome.CANCELLED) and not felt.guarded
    decision = None if interrupted or felt.position.size == 0 else decide(plan, felt.position, felt.effort)
    final = felt.final
    for _ in range(2):
        if abs(final - plan.start) <= 0.25 * plan.return_tolerance:
            break
        back = yield Return(plan.joint, plan.start, plan.speed, s.motion_timeout)
        if not isinstance(back, Felt):
            raise ProbeError(f'{plan.joint}: Return must be answered with Felt, got {type(back).__name__}')
        final = back.final
    settled = yield Settle(plan.joint, s.settle_time, s.motion_timeout)
    if not isinstance(settled, Settled):
        raise ProbeError(f'{plan.joint}: Settle must be answered with Settled, got {type(settled).__name__}')
    if settled.position is None:
        return ProbeFailure(plan.joint, ProbeFailureKind.NOT_STILL,
                            f'not still for {s.settle_time:g} s within {s.motion_timeout:g} s after the probe')
    if abs(settled.position - plan.start) > plan.return_tolerance:
        return ProbeFailure(plan.joint, ProbeFailureKind.NOT_RETURNED,
                            f'left at {settled.position:.5g}, {abs(settled.position - plan.start):.3g} from where it '
                            f'was found ({plan.start:.5g}; tolerance {plan.return_tolerance:.3g})')
    if decision is None:
        return ProbeFailure(plan.joint, ProbeFailureKind.INTERRUPTED,
                            f'the push was {felt.outcome.name.lower()} ({felt.message or "no reason given"}); '
                            'the joint is back where it was found')
    return ProbeDecision(decision.joint, decision.locked, decision.p_wrong, decision.share, decision.push,
                         settled.t - felt.started)


class Stillness:
    """Tells when a joint has been still (not faster than the border learning's MOVING_SPEED) for `seconds`."""

    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self._since: float | None = None

    def add(self, t: float, velocity: float) -> bool:
        """Feed one joint state; True once the joint has been still for `seconds` up to `t`."""
        if not math.isfinite(velocity) or abs(velocity) > MOVING_SPEED:
            self._since = None
            return False
        if self._since is None:
            self._since = t
        return t - self._since >= self.seconds
