"""jointdep_node.moves without a server: which goals are refused and why, and the outcome <-> GoalStatus mapping."""

from __future__ import annotations

import math

import pytest
from action_msgs.msg import GoalStatus

from jointdep_core.explorer import MotionOutcome
from jointdep_core.world import load_world
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import STATUS, GoalRules, Refusal, ended, finish, refusal

RULES = GoalRules.of_world(load_world('pr2_cabinet'))
INVALID, LIMITS, BUSY = MotionOutcome.REJECTED_INVALID, MotionOutcome.REJECTED_LIMITS, MotionOutcome.REJECTED_BUSY


def _goal(names: list[str], positions: list[float], max_velocity: float = 0.0) -> MoveJoints.Goal:
    return MoveJoints.Goal(names=names, positions=positions, max_velocity=max_velocity)


@pytest.mark.parametrize(('names', 'positions', 'speed', 'expected'), [
    ([], [], 0.0, Refusal(INVALID, 'names is empty: nothing to move')),
    (['key'] * 3, [0.0] * 3, 0.0, Refusal(INVALID, '3 names, but only 2 joints can be moved')),
    (['key'], [1.0, 2.0], 0.0, Refusal(INVALID, 'names (1) and positions (2) differ in length')),
    (['key', 'key'], [1.0, 2.0], 0.0, Refusal(INVALID, 'a joint is named twice: key')),
    (['lid'], [0.1], 0.0, Refusal(INVALID, "unknown joint 'lid'; known joints: drawer, key")),
    (['key'], [math.nan], 0.0, Refusal(INVALID, 'target of key is not finite')),
    (['drawer'], [0.9], 0.0, Refusal(LIMITS, 'target 0.9 of drawer is outside its limits [0, 0.35]')),
    (['key'], [1.0], -1.0, Refusal(INVALID, 'max_velocity -1: need a finite value >= 0 (0: the server default)')),
    (['key'], [1.0], math.nan, Refusal(INVALID, 'max_velocity nan: need a finite value >= 0 (0: the server default)')),
])
def test_a_malformed_or_out_of_limits_goal_is_refused_with_its_reason(names, positions, speed, expected) -> None:
    assert refusal(_goal(names, positions, speed), RULES, busy=False) == expected
    assert refusal(_goal(names, positions, speed), RULES, busy=True) == expected    # what is wrong comes first


def test_a_good_goal_is_refused_only_by_the_servers_state() -> None:
    goal = _goal(['drawer', 'key'], [0.35, 0.0], 0.2)
    assert refusal(goal, RULES, busy=False) is None
    assert refusal(goal, RULES, busy=True) == Refusal(BUSY, 'another motion is in progress')
    assert refusal(goal, RULES, busy=False, heard={'key'}) == \
        Refusal(INVALID, 'no joint state of drawer yet: where it is now is not known')
    assert refusal(goal, GoalRules(RULES.limits, 'the gripper holds key'), busy=False) is None
    assert refusal(_goal(['lid'], [0.0]), GoalRules(RULES.limits, 'the gripper holds key'), busy=False) == \
        Refusal(INVALID, "unknown joint 'lid'; the gripper holds key")


def test_a_server_that_takes_any_joint_still_refuses_non_finite_targets_and_long_names_are_cut() -> None:
    anything = GoalRules(None)
    assert refusal(_goal(['lid'], [42.0]), anything, busy=False) is None
    assert refusal(_goal(['lid'], [math.inf]), anything, busy=False) == Refusal(INVALID, 'target of lid is not finite')
    unheard = refusal(_goal(['x' * 100_000], [0.0]), anything, busy=False, heard={})
    assert unheard == Refusal(INVALID, f'no joint state of {"x" * 40}... yet: where it is now is not known')


def test_every_outcome_of_an_accepted_goal_has_one_status_and_a_refusal_none() -> None:
    assert {outcome for outcome in MotionOutcome if outcome.moved} == set(STATUS)
    assert STATUS == {MotionOutcome.REACHED: GoalStatus.STATUS_SUCCEEDED,
                      MotionOutcome.BLOCKED: GoalStatus.STATUS_ABORTED,
                      MotionOutcome.TIMED_OUT: GoalStatus.STATUS_ABORTED,
                      MotionOutcome.CANCELLED: GoalStatus.STATUS_CANCELED}


class _Handle:
    """A ServerGoalHandle's ending calls, recorded."""

    def __init__(self) -> None:
        self.calls: list[str] = []

    def succeed(self) -> None:
        self.calls.append('succeed')

    def abort(self) -> None:
        self.calls.append('abort')

    def canceled(self) -> None:
        self.calls.append('canceled')


@pytest.mark.parametrize(('outcome', 'call'), [(MotionOutcome.REACHED, 'succeed'), (MotionOutcome.BLOCKED, 'abort'),
                                               (MotionOutcome.TIMED_OUT, 'abort'),
                                               (MotionOutcome.CANCELLED, 'canceled')])
def test_finish_ends_a_goal_with_its_outcomes_status_and_the_client_reads_the_outcome_back(outcome, call) -> None:
    handle = _Handle()
    result = finish(handle, outcome, [0.25], 'why')   # type: ignore[arg-type]
    assert handle.calls == [call]
    assert (result.outcome, result.reached, list(result.achieved), result.message) == \
        (int(outcome), outcome is MotionOutcome.REACHED, [0.25], 'why')
    assert ended(STATUS[outcome], result) is outcome


def test_a_refusal_is_no_outcome_of_an_accepted_goal() -> None:
    with pytest.raises(ValueError, match='REJECTED_BUSY is no outcome of an accepted goal'):
        finish(_Handle(), MotionOutcome.REJECTED_BUSY, [], '')   # type: ignore[arg-type]


def test_a_status_that_disagrees_with_the_outcome_is_no_evidence_and_an_unfinished_goal_timed_out() -> None:
    def result(outcome: int) -> MoveJoints.Result:
        return MoveJoints.Result(outcome=outcome)

    assert ended(GoalStatus.STATUS_SUCCEEDED, result(MoveJoints.Result.BLOCKED)) is INVALID
    assert ended(GoalStatus.STATUS_ABORTED, result(MoveJoints.Result.REACHED)) is INVALID
    assert ended(GoalStatus.STATUS_ABORTED, result(MoveJoints.Result.REJECTED_LIMITS)) is INVALID
    assert ended(GoalStatus.STATUS_ABORTED, result(99)) is INVALID
    assert ended(GoalStatus.STATUS_CANCELED, result(MoveJoints.Result.REACHED)) is MotionOutcome.CANCELLED
    assert ended(GoalStatus.STATUS_UNKNOWN, result(MoveJoints.Result.REACHED)) is MotionOutcome.TIMED_OUT
