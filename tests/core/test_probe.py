"""The probe's plan, decision rule and program (jointdep_core.probe) on hand-made samples and scripted drivers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from jointdep_core.changepoint.stream import MOVING_SPEED
from jointdep_core.explorer import MotionOutcome
from jointdep_core.probe import (Felt, ProbeDecision, ProbeError, ProbeFailure, ProbeFailureKind, ProbeSettings,
                                 Push, Return, Settle, Settled, Stillness, decide, plan_probe, probe_program)
from jointdep_core.world import load_world

WORLD = load_world('pr2_cabinet')
DRAWER, KEY = WORLD.joint('drawer'), WORLD.joint('key')
S = ProbeSettings()


def _felt(outcome: MotionOutcome, positions: list[float], efforts: list[float], *, guarded: bool = False,
          started: float = 10.0) -> Felt:
    t = started + 0.01 * np.arange(1, len(positions) + 1)
    final = positions[-1] if positions else math.nan
    return Felt(outcome, guarded, t, np.array(positions), np.array(efforts), final, started,
                float(t[-1]) if len(t) else started)


def test_plan_pushes_towards_the_side_with_more_room_by_the_distance_of_its_kind() -> None:
    at_lower = plan_probe(DRAWER, 0.0)
    assert (at_lower.direction, at_lower.target, at_lower.force_limit) == (1.0, S.distance_prismatic,
                                                                          S.force_limit_prismatic)
    at_upper = plan_probe(DRAWER, DRAWER.upper)
    assert at_upper.direction == -1.0
    assert at_upper.target == pytest.approx(DRAWER.upper - S.distance_prismatic)
    near_upper = plan_probe(KEY, 3.0)
    assert near_upper.direction == -1.0 and near_upper.distance == S.distance_revolute
    assert near_upper.speed == S.speed_revolute and near_upper.force_limit == S.force_limit_revolute
    assert plan_probe(KEY, 1.0).direction == 1.0


def test_plan_refuses_a_distance_that_would_relearn_borders_and_a_range_too_short() -> None:
    with pytest.raises(ProbeError, match=r'key: probe distance 0\.04 would re-learn its borders'):
        plan_probe(KEY, 1.0, ProbeSettings(distance_revolute=0.04))
    short = dataclasses.replace(DRAWER, upper=0.005)
    with pytest.raises(ProbeError, match=r'too short for a probe of 0\.008'):
        plan_probe(short, 0.0)
    with pytest.raises(ProbeError, match='non-finite position'):
        plan_probe(KEY, math.nan)


@pytest.mark.parametrize(('settings', 'message'), [
    ({'distance_revolute': 0.0}, 'distance_revolute: need a finite value > 0, got 0.0'),
    ({'speed_prismatic': math.inf}, 'speed_prismatic: need a finite value > 0'),
    ({'free_share': 1.0}, r'free_share: need a value in \(0, 1\), got 1.0'),
    ({'p_wrong_floor': 0.2, 'p_wrong_max': 0.1}, 'need 0 <= floor <= max < 0.5'),
    ({'p_wrong_max': 0.5}, 'need 0 <= floor <= max < 0.5'),
    ({'p_wrong_inconsistent': -0.1}, r'p_wrong_inconsistent: need a value in \[0, 0.5\)'),
])
def test_settings_name_the_bad_value(settings: dict[str, float], message: str) -> None:
    with pytest.raises(ProbeError, match=message):
        ProbeSettings(**settings)


def test_decision_of_a_joint_that_gives_is_unlocked_with_the_floor() -> None:
    plan = plan_probe(DRAWER, 0.1)
    positions = list(0.1 + np.linspace(0.0, plan.distance, 20))
    decision = decide(plan, positions, [5.0] * 20)
    assert not decision.locked
    assert decision.share == pytest.approx(1.0)
    assert decision.push == pytest.approx(5.0)
    assert decision.p_wrong == S.p_wrong_floor


def test_decision_of_a_joint_that_holds_under_the_force_limit_is_locked_with_the_floor() -> None:
    plan = plan_probe(KEY, 3.0)          # pushed downwards: the force along the push is negative effort
    decision = decide(plan, [3.0, 3.0 + 1e-4, 3.0 + 2e-4], [0.0, -1.0, -2.5])
    assert decision.locked
    assert decision.share == 0.0            # moving away from the target is no travel
    assert decision.push == pytest.approx(2.5)
    assert decision.p_wrong == S.p_wrong_floor


def test_confidence_falls_linearly_to_the_boundary_and_an_inconsistent_force_is_doubted() -> None:
    plan = plan_probe(DRAWER, 0.1)
    half = decide(plan, [0.1, 0.1 + 0.5 * plan.distance], [0.0, 25.0])
    assert not half.locked                  # share == free_share counts as giving
    assert half.p_wrong == pytest.approx(S.p_wrong_max)
    share = 0.35                            # 0.15 from the boundary: half of sure_margin
    partly = decide(plan, [0.1, 0.1 + share * plan.distance], [0.0, 25.0])
    assert partly.locked
    assert partly.p_wrong == pytest.approx(S.p_wrong_floor + 0.5 * (S.p_wrong_max - S.p_wrong_floor))
    not_pushed = decide(plan, [0.1, 0.1], [0.0, 3.0])      # did not give, but was pushed gently
    assert not_pushed.locked and not_pushed.p_wrong == S.p_wrong_inconsistent
    hard = decide(plan, [0.1, 0.1 + plan.distance], [0.0, 30.0])   # gave, but only under the full limit
    assert not hard.locked and hard.p_wrong == S.p_wrong_inconsistent
    unknown_force = decide(plan, [0.1, 0.1 + plan.distance], [math.nan, math.nan])
    assert unknown_force.push == 0.0 and unknown_force.p_wrong == S.p_wrong_floor
    with pytest.raises(ProbeError, match='drawer: no joint state of the push'):
        decide(plan, [], [])


def test_guard_trips_at_the_force_limit_only_while_the_joint_has_not_given() -> None:
    plan = plan_probe(DRAWER, 0.1)
    assert plan.trips(0.1, S.force_limit_prismatic)
    assert not plan.trips(0.1, S.force_limit_prismatic - 0.1)
    assert not plan.trips(0.1, -100.0)                       # pulling the other way is not this push
    assert not plan.trips(0.1 + 0.6 * plan.distance, 100.0)  # it gave: a stiff joint, not a lock


def _run(plan, answers):
    """Drive probe_program with scripted answers; returns (commands seen, result)."""
    program = probe_program(plan)
    commands = []
    answer = None
    answers = iter(answers)
    while True:
        try:
            command = program.send(answer)
        except StopIteration as stop:
            return commands, stop.value
        commands.append(command)
        answer = next(answers)(command)


def test_program_of_a_free_joint_pushes_returns_settles_and_answers_with_the_simulated_duration() -> None:
    plan = plan_probe(DRAWER, 0.1)
    out = _felt(MotionOutcome.REACHED, [0.1, 0.104, 0.108], [4.0, 5.0, 5.0], started=10.0)
    back = _felt(MotionOutcome.REACHED, [0.104, 0.1], [-5.0, -5.0], started=10.5)
    commands, result = _run(plan, [lambda c: out, lambda c: back, lambda c: Settled(0.1, 11.25)])
    assert [type(c) for c in commands] == [Push, Return, Settle]
    assert commands[1].target == 0.1 and commands[2].seconds == S.settle_time
    assert isinstance(result, ProbeDecision)
    assert not result.locked and result.seconds == pytest.approx(1.25)


def test_program_of_a_locked_joint_stopped_by_the_guard_needs_no_return() -> None:
    plan = plan_probe(DRAWER, 0.1)
    held = _felt(MotionOutcome.CANCELLED, [0.1, 0.1], [10.0, 21.0], guarded=True)
    commands, result = _run(plan, [lambda c: held, lambda c: Settled(0.1, 10.5)])
    assert [type(c) for c in commands] == [Push, Settle]
    assert isinstance(result, ProbeDecision) and result.locked


def test_program_fails_with_the_reason_when_the_push_is_rejected() -> None:
    plan = plan_probe(DRAWER, 0.1)
    rejected = Felt(MotionOutcome.REJECTED_BUSY, False, np.zeros(0), np.zeros(0), np.zeros(0), 0.1, 0.0, 0.0,
                    'another motion is in progress')
    commands, result = _run(plan, [lambda c: rejected])
    assert len(commands) == 1
    assert isinstance(result, ProbeFailure) and result.kind is ProbeFailureKind.REJECTED
    assert result.describe() == 'probe of drawer rejected: the push was rejected_busy (another motion is in progress)'


def test_program_interrupted_brings_the_joint_back_and_still_gives_no_answer() -> None:
    plan = plan_probe(DRAWER, 0.1)
    cut = _felt(MotionOutcome.TIMED_OUT, [0.1, 0.105], [5.0, 5.0])
    back = _felt(MotionOutcome.REACHED, [0.1], [0.0])
    commands, result = _run(plan, [lambda c: cut, lambda c: back, lambda c: Settled(0.1, 12.0)])
    assert [type(c) for c in commands] == [Push, Return, Settle]
    assert isinstance(result, ProbeFailure) and result.kind is ProbeFailureKind.INTERRUPTED
    assert 'back where it was found' in result.reason


def test_program_that_cannot_return_the_joint_tries_twice_and_fails() -> None:
    plan = plan_probe(DRAWER, 0.1)
    out = _felt(MotionOutcome.REACHED, [0.1, 0.108], [5.0, 5.0])
    stuck = _felt(MotionOutcome.BLOCKED, [0.108], [40.0])
    commands, result = _run(plan, [lambda c: out, lambda c: stuck, lambda c: stuck, lambda c: Settled(0.108, 13.0)])
    assert [type(c) for c in commands] == [Push, Return, Return, Settle]
    assert isinstance(result, ProbeFailure) and result.kind is ProbeFailureKind.NOT_RETURNED
    assert 'left at 0.108' in result.reason


def test_program_whose_joint_never_comes_to_rest_fails() -> None:
    plan = plan_probe(DRAWER, 0.1)
    held = _felt(MotionOutcome.BLOCKED, [0.1, 0.1], [40.0, 40.0])
    _, result = _run(plan, [lambda c: held, lambda c: Settled(None, 20.0)])
    assert isinstance(result, ProbeFailure) and result.kind is ProbeFailureKind.NOT_STILL


def test_program_refuses_answers_of_the_wrong_type() -> None:
    with pytest.raises(ProbeError, match='Push must be answered with Felt, got NoneType'):
        _run(plan_probe(DRAWER, 0.1), [lambda c: None])


def test_stillness_needs_the_whole_time_below_the_moving_speed() -> None:
    still = Stillness(0.3)
    assert not still.add(0.0, 0.0)
    assert not still.add(0.2, 0.5 * MOVING_SPEED)
    assert not still.add(0.25, 2.0 * MOVING_SPEED)     # moved: starts over
    assert not still.add(0.3, 0.0)
    assert not still.add(0.5, math.nan)                # unknown velocity is not still
    assert not still.add(0.6, 0.0)
    assert still.add(0.9, 0.0)
