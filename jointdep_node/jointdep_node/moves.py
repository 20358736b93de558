"""MoveJoints goals: refused at the goal response with a reason the client reads, ended with their outcome's status.

A server decides in its goal callback (as ros2_control's joint trajectory controller does): a goal
that is malformed (REJECTED_INVALID: no names, lengths that differ, a repeated or unknown joint, a
non-finite value, a bad speed), outside the limits (REJECTED_LIMITS) or sent while another motion
is underway (REJECTED_BUSY) is rejected (GoalResponse.REJECT) and nothing moves; `refusal` decides
which, for every server. ROS 2's goal response says only "accepted", so `MoveServer` also publishes
each refusal as a GoalRefusal (goal id, outcome, message) on `refusals_of(<action>)` (reliable,
transient-local, the last REFUSAL_HISTORY kept: a client whose subscription matches late still gets
it); a client's `Refusals` matches the id of its rejected goal. An accepted goal ends with the status
of its outcome (STATUS: REACHED SUCCEEDED; BLOCKED and TIMED_OUT ABORTED; CANCELLED CANCELED):
servers end it with `finish`, clients read it with `ended`.
"""

from __future__ import annotations

import math
import time
from collections import Counter, OrderedDict
from collections.abc import Callable, Container, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from action_msgs.msg import GoalStatus
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.action.client import ClientGoalHandle
from rclpy.action.server import ServerGoalHandle, default_handle_accepted_callback
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node

from jointdep_core.explorer import MotionOutcome
from jointdep_core.world_types import World
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.msg import GoalRefusal
from jointdep_node.handshake import is_refused_goal
from jointdep_node.names import refusals_of
from jointdep_node.qos import REFUSAL_HISTORY, state_qos

__all__ = ['REASON_WAIT', 'STATUS', 'GoalRules', 'MoveServer', 'Refusal', 'Refusals', 'ended', 'finish', 'refusal']

# [s] a client waits for the reason of a rejected goal before it says the reason was not heard
REASON_WAIT = 10.0
# The status an accepted goal ends with, by its outcome (a REJECTED_ outcome is never one of an accepted goal).
STATUS: Mapping[MotionOutcome, int] = {
    MotionOutcome.REACHED: GoalStatus.STATUS_SUCCEEDED,
    MotionOutcome.BLOCKED: GoalStatus.STATUS_ABORTED,
    MotionOutcome.TIMED_OUT: GoalStatus.STATUS_ABORTED,
    MotionOutcome.CANCELLED: GoalStatus.STATUS_CANCELED,
}
_SHOWN = 40      # characters of a joint name a reason shows


class Refusal(NamedTuple):
    """Why a goal was rejected: a REJECTED_ outcome and a message naming the joint or field at fault."""

    outcome: MotionOutcome
    message: str


@dataclass(frozen=True)
class GoalRules:
    """The joints a server moves, with their limits (None: any name), and what it says after an unknown joint."""

    limits: Mapping[str, tuple[float, float]] | None
    movable: str = ''          # '' : "known joints: <the names>"

    @classmethod
    def of_world(cls, world: World) -> GoalRules:
        """Every joint of `world`, within its limits."""
        return cls({joint.name: (joint.lower, joint.upper) for joint in world.joints})


def _short(name: str) -> str:
    """A joint name as a reason shows it: at most _SHOWN characters."""
    return name if len(name) <= _SHOWN else name[:_SHOWN] + '...'


def refusal(goal: Any, rules: GoalRules, *, busy: bool, heard: Container[str] | None = None) -> Refusal | None:
    """Why a server with `rules` must reject `goal` now, or None to accept it.

    In this order: the goal's form (no names, more names than joints, lengths that differ, a repeated
    or unknown joint), its values (a non-finite target, one outside its limits, a speed that is not
    finite and >= 0), then the server's state: a joint not in `heard` (the joints whose position it has
    heard, if it needs them; REJECTED_INVALID) and `busy` (another motion underway).
    """
    names, positions = list(goal.names), list(goal.positions)
    limits = rules.limits

    def invalid(message: str) -> Refusal:
        return Refusal(MotionOutcome.REJECTED_INVALID, message)

    if not names:
        return invalid('names is empty: nothing to move')
    if limits is not None and len(names) > len(limits):     # first: the checks below cost at most a bound
        return invalid(f'{len(names)} names, but only {len(limits)} joints can be moved')
    if len(names) != len(positions):
        return invalid(f'names ({len(names)}) and positions ({len(positions)}) differ in length')
    repeated = sorted(name for name, count in Counter(names).items() if count > 1)
    if repeated:
        return invalid(f'a joint is named twice: {", ".join(_short(name) for name in repeated)}')
    if limits is not None:
        unknown = next((name for name in names if name not in limits), None)
        if unknown is not None:
            known = rules.movable or 'known joints: ' + ', '.join(limits)
            return invalid(f'unknown joint {_short(unknown)!r}; {known}')
    for name, target in zip(names, positions):
        if not math.isfinite(target):
            return invalid(f'target of {name} is not finite')
        lower, upper = limits[name] if limits is not None else (-math.inf, math.inf)
        if not lower - 1e-9 <= target <= upper + 1e-9:
            return Refusal(MotionOutcome.REJECTED_LIMITS,
                           f'target {target:g} of {name} is outside its limits [{lower:g}, {upper:g}]')
    if not (math.isfinite(goal.max_velocity) and goal.max_velocity >= 0.0):
        return invalid(f'max_velocity {goal.max_velocity:g}: need a finite value >= 0 (0: the server default)')
    if heard is not None:
        unheard = next((name for name in names if name not in heard), None)
        if unheard is not None:
            return invalid(f'no joint state of {_short(unheard)} yet: where it is now is not known')
    if busy:
        return Refusal(MotionOutcome.REJECTED_BUSY, 'another motion is in progress')
    return None


def _accept_cancel(_handle: ServerGoalHandle) -> CancelResponse:
    return CancelResponse.ACCEPT


class MoveServer(ActionServer):
    """rclpy's ActionServer of MoveJoints whose goal callback is `decide(goal) -> Refusal | None`.

    A refusal is rejected at the goal response, published on `refusals_of(name)` and logged (as
    information for a client's handshake, jointdep_node.handshake; else as a warning). `decide` must
    also reserve the server for a goal it accepts: another goal may be decided before this one runs.
    Cancels are accepted unless `cancel_callback` says otherwise; `handle_accepted_callback` is rclpy's
    (by default it starts `execute` at once).
    """

    def __init__(self, node: Node, name: str, execute: Callable[[ServerGoalHandle], Any],
                 decide: Callable[[Any], Refusal | None], *, callback_group: CallbackGroup | None = None,
                 cancel_callback: Callable[[ServerGoalHandle], CancelResponse] = _accept_cancel,
                 handle_accepted_callback: Callable[[ServerGoalHandle], None] = default_handle_accepted_callback
                 ) -> None:
        self._decide = decide
        self._clock = node.get_clock()
        self._logger = node.get_logger()
        self._taken: Any = None              # the id of the goal request being decided
        self._refusals = node.create_publisher(GoalRefusal, refusals_of(name), state_qos(REFUSAL_HISTORY))
        super().__init__(node, MoveJoints, name, execute, goal_callback=self._on_goal,
                         cancel_callback=cancel_callback, handle_accepted_callback=handle_accepted_callback,
                         callback_group=callback_group)

    async def execute(self, taken_data: Any) -> None:
        """ActionServer.execute, with the goal's id kept for the goal callback: rclpy hands that callback the goal
        without its id, and calls it before anything is awaited."""
        if 'goal' in taken_data:
            self._taken = taken_data['goal'][1].goal_id
        await super().execute(taken_data)

    def _on_goal(self, goal: Any) -> GoalResponse:
        refused = self._decide(goal)
        if refused is None:
            return GoalResponse.ACCEPT
        message = GoalRefusal(goal_id=self._taken, outcome=int(refused.outcome), message=refused.message)
        message.header.stamp = self._clock.now().to_msg()
        self._refusals.publish(message)
        if is_refused_goal(goal):      # rclpy: one call site, one severity
            self._logger.info(f'MoveJoints goal rejected: {refused.message}')
        else:
            self._logger.warning(f'MoveJoints goal rejected: {refused.message}')
        return GoalResponse.REJECT


def finish(handle: ServerGoalHandle, outcome: MotionOutcome, achieved: Sequence[float],
           message: str) -> MoveJoints.Result:
    """End an accepted goal with the status of `outcome` (STATUS); the result to return."""
    status = STATUS.get(outcome)
    if status is None:
        raise ValueError(f'{outcome.name} is no outcome of an accepted goal (reject it in the goal callback)')
    if status == GoalStatus.STATUS_SUCCEEDED:
        handle.succeed()
    elif status == GoalStatus.STATUS_ABORTED:
        handle.abort()
    else:
        handle.canceled()
    return MoveJoints.Result(outcome=int(outcome), reached=outcome is MotionOutcome.REACHED,
                             achieved=[float(value) for value in achieved], message=message)


def ended(status: int, result: Any) -> MotionOutcome:
    """The outcome of an accepted goal from its final status and result.

    CANCELLED for a cancelled goal; the result's outcome when the status is the one it ends with;
    REJECTED_INVALID (no evidence either way) when they disagree or the outcome is not one an accepted
    goal has (a server that breaks the contract); TIMED_OUT for any other status (the goal did not end).
    """
    if status == GoalStatus.STATUS_CANCELED:
        return MotionOutcome.CANCELLED
    if status not in (GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED):
        return MotionOutcome.TIMED_OUT
    try:
        outcome = MotionOutcome(int(result.outcome))
    except ValueError:
        return MotionOutcome.REJECTED_INVALID
    return outcome if STATUS.get(outcome) == status else MotionOutcome.REJECTED_INVALID


class Refusals:
    """The refusals a MoveJoints server publishes, as one of its clients hears them: `of(handle)` says why
    the server rejected that goal."""

    def __init__(self, node: Node, action: str, *, callback_group: CallbackGroup | None = None,
                 wait: float = REASON_WAIT) -> None:
        """Listens to `refusals_of(action)` (resolved in `node`'s namespace, as the action is)."""
        self._wait = wait
        self._heard: OrderedDict[bytes, Refusal] = OrderedDict()     # the latest of every client's refusals
        self._asked: dict[bytes, float] = {}                          # goal id -> when `of` was first asked
        self.topic = node.create_subscription(GoalRefusal, refusals_of(action), self._on_refusal,
                                              state_qos(REFUSAL_HISTORY), callback_group=callback_group).topic_name

    def _on_refusal(self, message: GoalRefusal) -> None:
        try:
            outcome = MotionOutcome(int(message.outcome))
        except ValueError:
            outcome = MotionOutcome.REJECTED_INVALID
        if outcome.moved:       # not a refusal's outcome: the goal was rejected all the same
            outcome = MotionOutcome.REJECTED_INVALID
        self._heard[bytes(message.goal_id.uuid)] = Refusal(outcome, str(message.message))
        while len(self._heard) > 4 * REFUSAL_HISTORY:
            self._heard.popitem(last=False)

    def of(self, handle: ClientGoalHandle) -> Refusal | None:
        """Why the server rejected `handle`'s goal: its refusal once heard; None while it is awaited; after
        `wait` seconds (from the first call for this goal) unheard, a REJECTED_INVALID saying so."""
        goal_id = bytes(handle.goal_id.uuid)
        heard = self._heard.pop(goal_id, None)
        asked = self._asked.setdefault(goal_id, time.monotonic())
        if heard is None and time.monotonic() - asked < self._wait:
            return None
        del self._asked[goal_id]
        return heard or Refusal(MotionOutcome.REJECTED_INVALID,
                                f'rejected; no reason on {self.topic} within {self._wait:g} s')
