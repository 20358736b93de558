"""The explorer's commands carried out on a world's ground truth at once: the core loop of tests and benchmarks.

A motion reaches its targets joint by joint in the order given unless a lock holds the joint at the
configuration the motion has reached so far (then it is BLOCKED there); the oracle answers
`World.is_locked`; borders are whatever segmentations the belief was given (no learning).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from jointdep_core.belief import Belief
from jointdep_core.explorer import (Chosen, Decide, Explorer, ExplorerError, Learn, Move, MotionOutcome, MoveResult,
                                    Query, QueryResult, Record, drive)
from jointdep_core.world_types import World

__all__ = ['IdealDriver']


class IdealDriver:
    """Runs an Explorer's program on `world`'s ground truth; `belief` is updated with every Record."""

    def __init__(self, world: World, belief: Belief, configuration: Mapping[str, float] | None = None, *,
                 on_record: Callable[[Record, Belief], None] | None = None) -> None:
        self.world = world
        self.belief = belief
        self.configuration = dict(configuration or {joint.name: joint.lower for joint in world.joints})
        self._on_record = on_record

    def run(self, explorer: Explorer) -> None:
        """Carry out the whole program."""
        drive(explorer.program(self.configuration), self.execute)

    def execute(self, command: object) -> object:
        """One command's answer (see jointdep_core.explorer)."""
        if isinstance(command, Move):
            outcome = MotionOutcome.REACHED
            for name, target in command.targets.items():
                if self.world.is_locked(name, self.configuration):
                    outcome = MotionOutcome.BLOCKED
                    break
                self.configuration[name] = float(target)
            return MoveResult(outcome, dict(self.configuration))
        if isinstance(command, Query):
            return QueryResult(self.world.is_locked(command.joint, self.configuration), dict(self.configuration))
        if isinstance(command, Decide):
            return self.belief
        if isinstance(command, Record):
            self.belief.extend(command.observations)
            if self._on_record is not None:
                self._on_record(command, self.belief)
            return None
        if isinstance(command, (Learn, Chosen)):
            return None
        raise ExplorerError(f'unknown explorer command {command!r}')
