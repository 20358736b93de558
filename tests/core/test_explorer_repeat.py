"""A motion whose borders the border learning missed is repeated (back, then forth again), at most REPEATS times."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import pytest

from jointdep_core.belief import Belief
from jointdep_core.explorer import (REPEATS, Decide, Explorer, ExplorerError, ExplorerSettings, Learn, LearnOutcome,
                                    Move, drive)
from jointdep_core.ideal import IdealDriver
from jointdep_core.world import load_world

SETTINGS = ExplorerSettings(actions=3, candidates=200, seed=(4,))


def commands(learn: Callable[[Learn, int], object]) -> list[object]:
    """Every command of an exploration of pr2_cabinet on its ground truth; the k-th Learn is answered learn(cmd, k)."""
    world = load_world('pr2_cabinet')
    driver = IdealDriver(world, Belief(world))
    seen: list[object] = []
    learns: Iterator[int] = iter(range(1_000_000))

    def execute(command: object) -> object:
        seen.append(command)
        if isinstance(command, Learn):
            return learn(command, next(learns))
        return driver.execute(command)

    drive(Explorer(world, SETTINGS).program(driver.configuration), execute)
    return seen


def motions(seen: list[object]) -> list[object]:
    """The commands that act or decide (Moves, Learns, Decides), for comparing runs."""
    return [c for c in seen if isinstance(c, (Move, Learn, Decide))]


def test_learned_and_none_give_the_same_program_and_nothing_is_repeated() -> None:
    plain = commands(lambda _c, _k: None)
    explicit = commands(lambda _c, _k: LearnOutcome.LEARNED)
    assert motions(plain) == motions(explicit)
    assert all(c.repeat == 0 for c in plain if isinstance(c, Learn))


def test_a_missed_motion_is_moved_back_and_made_again_then_the_program_goes_on_as_before() -> None:
    plain = motions(commands(lambda _c, _k: None))
    missed = motions(commands(lambda _c, k: LearnOutcome.MISSED if k == 0 else None))
    at = next(i for i, c in enumerate(plain) if isinstance(c, Learn))      # the first motion waited for
    first_move, first_learn = plain[at - 1], plain[at]
    assert isinstance(first_move, Move) and isinstance(first_learn, Learn)
    (joint, _target), = first_move.targets.items()
    start = load_world('pr2_cabinet').joint(joint).lower
    back, back_learn, again, again_learn = missed[at + 1:at + 5]
    assert isinstance(back, Move) and back.targets == {joint: start} and back.step == first_move.step
    assert back_learn == Learn((joint,), 1)
    assert again == first_move and again_learn == Learn(first_learn.joints, 1)
    assert missed[:at + 1] + missed[at + 5:] == plain      # the repeat is all that changed


def test_a_motion_missed_every_time_is_repeated_repeats_times_then_the_program_goes_on() -> None:
    plain = motions(commands(lambda _c, _k: None))
    at = next(i for i, c in enumerate(plain) if isinstance(c, Learn))
    missed = motions(commands(lambda c, k: LearnOutcome.MISSED if k == 0 or c.repeat else None))
    repeats = [c.repeat for c in missed if isinstance(c, Learn) and c.repeat]
    assert repeats == [r for r in range(1, REPEATS + 1) for _ in range(2)]     # back and forth, each repeat
    assert missed[:at + 1] + missed[at + 1 + 4 * REPEATS:] == plain


def test_a_timed_out_wait_is_not_repeated() -> None:
    plain = motions(commands(lambda _c, _k: None))
    assert motions(commands(lambda _c, k: LearnOutcome.TIMED_OUT if k == 0 else None)) == plain


def test_learn_answered_with_anything_else_is_an_explorer_error() -> None:
    with pytest.raises(ExplorerError, match='Learn must be answered with a LearnOutcome or None'):
        commands(lambda _c, _k: True)
