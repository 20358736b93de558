"""The exploration policy, written once: the sweep, choosing actions, turning outcomes into evidence.

`Explorer.program` is a generator of commands (`Decide`, `Chosen`, `Move`, `Learn`, `Query`, `Record`): a
driver carries each one out and sends back its result. The batch experiment drives it against the
pybullet simulation directly; maxce_node drives it against the node graph (MoveJoints, the oracle,
belief_node). Every rule of the loop lives here, so both give the same actions for the same inputs:

- the sweep moves every joint to its upper limit, then its lower limit, then back to where it started
  (legs that would not move are skipped); whether the first leg moved the joint is one locking
  observation at the start; a leg blocked by a lock ends that joint's sweep;
- after every motion that moved its joint (more than MIN_TRACKED_BINS bins), the driver waits until
  that motion is finished and counted by the border learning (`Learn`), which re-learns the joint's
  borders from the effort along the joint if it moved more than MIN_LEARNED_BINS bins (see
  changepoint.stream); so every choice sees the borders of every motion before it;
- a motion whose borders did not arrive because the border learning never heard it (`Learn` answered
  MISSED: cpd_node stopped, its host hung) is repeated: back to where it started, then to its targets
  again, waiting for `Learn` after each, at most REPEATS times; then the loop goes on without those
  borders. A driver that hears every motion (the batch runner) answers `Learn` with None (learned),
  so its steps are never repeated;
- a step chooses with the strategy on the belief the driver hands over (`Decide`), with a generator
  seeded by (seed, step), so a restarted explorer continues the same random stream;
- a one-joint motion is evidence about its joint where it started: BLOCKED by a lock, the joint was
  locked there; REACHED, it was free (recorded for the strategies of COUNTS_REACHED_MOTIONS, and only
  when the step queries another joint, since the query would tell the same again; the paper's
  protocol counts queries and blocked motions only); rejected, cancelled and timed-out motions add
  nothing and are reported. Strategies never choose a target too near to be a motion (`is_motion`);
- the queried joint's answer is an observation at the configuration the oracle reports;
- the observations of a step are numbered (`index`, 0, 1, ... in the order the step made them) when
  it records them, so each has its own identity (exploration, step, index).
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Generator, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from jointdep_core.belief import Belief
from jointdep_core.changepoint.learner import default_bin_width
from jointdep_core.changepoint.stream import tracked
from jointdep_core.errors import JointdepError
from jointdep_core.observations import (Observation, failed_motion_observation, reached_motion_observation,
                                        sweep_observation)
from jointdep_core.segments import is_motion
from jointdep_core.strategies import (COUNTS_REACHED_MOTIONS, DEFAULT_CANDIDATES, OBJECTIVES, STRATEGIES, Action,
                                     choose_action)
from jointdep_core.world_types import World

__all__ = ['REPEATS', 'Chosen', 'Command', 'Decide', 'Explorer', 'ExplorerError', 'ExplorerSettings', 'Learn',
           'LearnOutcome', 'MotionOutcome', 'Move', 'MoveResult', 'Query', 'QueryResult', 'Record', 'StepReport',
           'drive']

REPEATS = 2     # a motion whose borders the border learning missed is repeated at most this often


class ExplorerError(JointdepError):
    """The explorer was set up or driven with something it cannot use."""


class MotionOutcome(enum.IntEnum):
    """What happened to a motion goal; the values are MoveJoints.Result's outcome constants."""

    REACHED = 0
    BLOCKED = 1
    REJECTED_LIMITS = 2
    REJECTED_BUSY = 3
    CANCELLED = 4
    TIMED_OUT = 5
    REJECTED_INVALID = 6

    @property
    def is_evidence(self) -> bool:
        """A motion held by a lock or run to its end says whether its joint was locked; the others say nothing."""
        return self in (MotionOutcome.BLOCKED, MotionOutcome.REACHED)

    @property
    def moved(self) -> bool:
        """Whether the robot may have moved (the motion ran, to its end or until it was stopped)."""
        return self in (MotionOutcome.REACHED, MotionOutcome.BLOCKED, MotionOutcome.CANCELLED,
                        MotionOutcome.TIMED_OUT)

    @property
    def label(self) -> str:
        """How records and episode lines write it: "reached", "blocked", ..."""
        return self.name.lower()


class LearnOutcome(enum.Enum):
    """How the wait for a motion's borders (`Learn`) ended."""

    LEARNED = 'learned'       # the border learning counted the motion (learned from it, or too short to learn)
    MISSED = 'missed'         # it never heard the motion and never will: the motion is repeated
    TIMED_OUT = 'timed_out'   # the driver stopped waiting; the motion may still be counted, so it is not repeated


@dataclass(frozen=True)
class Move:
    """Drive `targets` (joint -> position), one joint after another; answered with a MoveResult."""

    targets: dict[str, float]
    step: int
    sweep: bool


@dataclass(frozen=True)
class MoveResult:
    """The outcome of a Move and the configuration of every joint afterwards."""

    outcome: MotionOutcome
    configuration: dict[str, float]
    message: str = ''


@dataclass(frozen=True)
class Learn:
    """Wait until the borders of `joints` are re-learned from the motion just made; answered with a LearnOutcome
    (None: LEARNED). `repeat` > 0: the motion is the repeat-th repeat of one whose borders were MISSED."""

    joints: tuple[str, ...]
    repeat: int = 0


@dataclass(frozen=True)
class Query:
    """Ask the oracle whether `joint` is locked now; answered with a QueryResult, or None if it could not."""

    joint: str
    step: int


@dataclass(frozen=True)
class QueryResult:
    """The oracle's answer, the configuration it holds at, and the chance that it is wrong."""

    locked: bool
    configuration: dict[str, float]
    p_wrong: float = 0.0


@dataclass(frozen=True)
class Decide:
    """Choose step `step`'s action: the driver answers with the current Belief (its owner's state)."""

    step: int
    configuration: dict[str, float]


@dataclass(frozen=True)
class Chosen:
    """Step `step` will carry out `action` (drivers publish or log it); answered with None."""

    step: int
    action: Action


@dataclass(frozen=True)
class StepReport:
    """What one step did, for the driver's record (the experiment's step line, the node's log)."""

    step: int
    action: Action | None
    outcome: MotionOutcome | None
    failed_motion: str | None
    query: str | None
    locked: bool | None
    positions: dict[str, float] = field(default_factory=dict)
    message: str = ''


@dataclass(frozen=True)
class Record:
    """Add `observations` to the belief (the driver returns once its owner holds them); `report` says why."""

    observations: tuple[Observation, ...]
    report: StepReport | None


Command = Move | Learn | Query | Record | Decide | Chosen


@dataclass(frozen=True)
class ExplorerSettings:
    """The strategy and its budget: what `jointdep explore`, maxce_node and the experiment configure."""

    strategy: str = 'maxce'
    objective: str = 'kl'
    actions: int = 30
    candidates: int = DEFAULT_CANDIDATES
    seed: tuple[int, ...] = (0,)
    sweep: bool = True
    learn_borders: bool = True
    source: str = 'sim'
    exploration: str = ''

    def __post_init__(self) -> None:
        """Reject settings the loop cannot run with, naming them."""
        if self.strategy not in STRATEGIES:
            raise ExplorerError(f"strategy: {self.strategy!r} is not one of {', '.join(STRATEGIES)}")
        if self.objective not in OBJECTIVES:
            raise ExplorerError(f"objective: {self.objective!r} is not one of {', '.join(OBJECTIVES)}")
        for label, value in (('actions', self.actions), ('candidates', self.candidates)):
            if isinstance(value, bool) or not isinstance(value, int) or value < (0 if label == 'actions' else 1):
                raise ExplorerError(f'{label}: need an integer >= {0 if label == "actions" else 1}, got {value!r}')
        if not self.seed or not all(isinstance(s, int) and s >= 0 for s in self.seed):
            raise ExplorerError(f'seed: need non-negative integers, got {self.seed!r}')


def drive(program: Generator[Command, object, None], execute: Callable[[Command], object]) -> None:
    """Carry out `program` to its end: every command is answered with `execute(command)`."""
    answer: object = None
    while True:
        try:
            command = program.send(answer)
        except StopIteration:
            return
        answer = execute(command)


class Explorer:
    """The loop of one exploration of `world`; see the module docstring for its rules."""

    def __init__(self, world: World, settings: ExplorerSettings) -> None:
        self.world = world
        self.settings = settings
        self._bin_width = {joint.name: default_bin_width(joint) for joint in world.joints}

    def generator(self, step: int) -> np.random.Generator:
        """The random stream of step `step`: the same for a given seed, whoever runs it and whenever."""
        return np.random.default_rng(np.random.SeedSequence([*self.settings.seed, step]))

    def program(self, configuration: Mapping[str, float], *,
                first_step: int | None = None) -> Generator[Command, object, None]:
        """The whole exploration from `configuration`; `first_step` (see resume_point) continues one."""
        config = dict(configuration)
        if first_step is None:
            if self.settings.sweep:
                config = yield from self._sweep(config)
            first_step = 1
        for step in range(max(first_step, 1), self.settings.actions + 1):
            config = yield from self._step(step, config)

    # --- the sweep -----------------------------------------------------------------------------
    def _sweep(self, config: dict[str, float]) -> Generator[Command, object, dict[str, float]]:
        """Every joint to its upper limit, its lower limit and back; one observation per joint."""
        observations = []
        for joint in self.world.joints:
            start = dict(config)
            moved: bool | None = None
            for target in (joint.upper, joint.lower, start[joint.name]):
                if not self._apart(joint.name, config[joint.name], target):
                    continue
                result = yield from self._move({joint.name: target}, 0, sweep=True, config=config)
                if moved is None and result.outcome in (MotionOutcome.REACHED, MotionOutcome.BLOCKED):
                    moved = result.outcome is MotionOutcome.REACHED
                config = result.configuration
                if result.outcome is not MotionOutcome.REACHED:
                    break
            if moved is not None:
                observations.append(self._stamped(sweep_observation(joint.name, moved, start)))
        yield Record(_numbered(observations), None)
        return config

    # --- one step ------------------------------------------------------------------------------
    def _step(self, step: int, config: dict[str, float]) -> Generator[Command, object, dict[str, float]]:
        """Choose, move, learn, query, record."""
        belief = yield Decide(step, dict(config))
        if not isinstance(belief, Belief):
            raise ExplorerError(f'step {step}: Decide must be answered with a Belief, got {type(belief).__name__}')
        s = self.settings
        action = choose_action(belief, config, strategy=s.strategy, rng=self.generator(step),
                               candidates=s.candidates, objective=s.objective)
        yield Chosen(step, action)
        start = dict(config)
        outcome: MotionOutcome | None = None
        message = ''
        evidence: list[Observation] = []
        failed: str | None = None
        if action.moved:
            result = yield from self._move({n: action.target[n] for n in action.moved}, step, sweep=False,
                                           config=config)
            outcome, message, config = result.outcome, result.message, result.configuration
            if len(action.moved) == 1 and outcome.is_evidence:
                if outcome is MotionOutcome.BLOCKED:
                    failed = action.moved[0]
                    evidence.append(self._stamped(failed_motion_observation(step, failed, start)))
                elif action.moved[0] != action.query_joint and s.strategy in COUNTS_REACHED_MOTIONS:
                    evidence.append(self._stamped(reached_motion_observation(step, action.moved[0], start)))
        answer = yield Query(action.query_joint, step)
        locked: bool | None = None
        if isinstance(answer, QueryResult):
            config = {name: answer.configuration.get(name, value) for name, value in config.items()}
            locked = answer.locked
            evidence.append(Observation(step, action.query_joint, answer.locked, dict(config), s.source,
                                        s.exploration, answer.p_wrong))
        elif answer is not None:
            raise ExplorerError(f'step {step}: Query must be answered with a QueryResult or None')
        report = StepReport(step, action, outcome, failed, action.query_joint, locked, dict(config),
                            message if answer is not None else f'{message}; the oracle did not answer'.lstrip('; '))
        yield Record(_numbered(evidence), report)
        return config

    def _move(self, targets: dict[str, float], step: int, *, sweep: bool,
              config: dict[str, float]) -> Generator[Command, object, MoveResult]:
        """Move, then wait for the borders of every joint that moved far enough; while they are MISSED, repeat the
        motion (back to `config`, last joint first, then to `targets` again), at most REPEATS times.

        The result is the first motion's outcome and message (the evidence: that motion started where the step
        observes) with the configuration after the last motion made.
        """
        first, learned = yield from self._motion(targets, step, sweep, config, 0)
        last = first
        for repeat in range(1, REPEATS + 1):
            if learned is not LearnOutcome.MISSED:
                break
            back = {name: config[name] for name in reversed(targets)
                    if self._apart(name, last.configuration[name], config[name])}
            if back:
                last, _ = yield from self._motion(back, step, sweep, last.configuration, repeat)
                if last.outcome is not MotionOutcome.REACHED:
                    break
            last, learned = yield from self._motion(targets, step, sweep, last.configuration, repeat)
        return MoveResult(first.outcome, last.configuration, first.message)

    def _motion(self, targets: dict[str, float], step: int, sweep: bool, config: dict[str, float],
                repeat: int) -> Generator[Command, object, tuple[MoveResult, LearnOutcome]]:
        """One Move from `config` and, if a joint moved far enough to be counted, the wait for its borders."""
        result = yield Move(targets, step, sweep)
        if not isinstance(result, MoveResult):
            raise ExplorerError(f'step {step}: Move must be answered with a MoveResult')
        after = {name: result.configuration.get(name, value) for name, value in config.items()}
        learned = LearnOutcome.LEARNED
        if self.settings.learn_borders and result.outcome.moved:
            joints = tuple(name for name in targets if tracked(self._bin_width[name], config[name], after[name]))
            if joints:
                answer = yield Learn(joints, repeat)
                if answer is not None and not isinstance(answer, LearnOutcome):
                    raise ExplorerError(f'step {step}: Learn must be answered with a LearnOutcome or None')
                learned = answer if answer is not None else LearnOutcome.LEARNED
        return MoveResult(result.outcome, after, result.message), learned

    def _apart(self, joint: str, position: float, target: float) -> bool:
        """Whether moving `joint` from `position` to `target` is a motion (`is_motion`)."""
        return bool(is_motion(self._bin_width[joint], position, target))

    def _stamped(self, observation: Observation) -> Observation:
        """The observation with this exploration's id and the simulator's certainty."""
        return replace(observation, exploration=self.settings.exploration, p_wrong=0.0)


def _numbered(observations: Sequence[Observation]) -> tuple[Observation, ...]:
    """The observations of one step with their index within it, in the order the step made them."""
    return tuple(replace(observation, index=index) for index, observation in enumerate(observations))

