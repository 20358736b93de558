"""Locking-state observations: what one query found, checked so it can always be logged and read back."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from jointdep_core.errors import JointdepError

__all__ = ['FAILED_MOTION', 'MOTION_SOURCES', 'REACHED_MOTION', 'SWEEP', 'Identified', 'Identity', 'Observation',
           'ObservationError', 'failed_motion_observation', 'format_identity', 'observation_identity',
           'reached_motion_observation', 'resume_point', 'sweep_observation']

FAILED_MOTION = 'failed_motion'
REACHED_MOTION = 'reached_motion'
SWEEP = 'sweep'
MOTION_SOURCES = (FAILED_MOTION, REACHED_MOTION)     # what a step's motion, not its query, showed
_KEYS = ('step', 'joint', 'locked', 'positions', 'source', 'exploration', 'p_wrong', 'index')

Identity = tuple[str, int, int]


class Identified(Protocol):
    """What carries an observation's identity: a core Observation or a LockingObservation message."""

    @property
    def exploration(self) -> str: ...

    @property
    def step(self) -> int: ...

    @property
    def index(self) -> int: ...


class ObservationError(JointdepError):
    """An observation or a line of an observation log is malformed."""


@dataclass(frozen=True)
class Observation:
    """Joint `joint` was found `locked` (or not) at the configuration `positions` [rad | m].

    `exploration` names the exploration that made it ('' = none given); `p_wrong` is the probability
    that the answer is flipped (0 for the simulator's ground truth); `index` numbers the observations
    of one step (0, 1, ... in the order the step made them), so (exploration, step, index) is the
    observation's identity (`observation_identity`).
    """

    step: int
    joint: str
    locked: bool
    positions: Mapping[str, float]
    source: str = ''
    exploration: str = ''
    p_wrong: float = 0.0
    index: int = 0

    def __post_init__(self) -> None:
        """Check the fields so a stored observation can always be written and read back."""
        for label, count in (('step', self.step), ('index', self.index)):
            if isinstance(count, bool) or not isinstance(count, int) or count < 0:
                raise ObservationError(f'{label}: expected an integer >= 0, got {count!r}')
        if not isinstance(self.joint, str) or not self.joint:
            raise ObservationError(f'joint: expected a non-empty string, got {self.joint!r}')
        if not isinstance(self.locked, bool):
            raise ObservationError(f'locked: expected true or false, got {self.locked!r}')
        if not isinstance(self.source, str):
            raise ObservationError(f'source: expected a string, got {self.source!r}')
        if not isinstance(self.exploration, str):
            raise ObservationError(f'exploration: expected a string, got {self.exploration!r}')
        if (isinstance(self.p_wrong, bool) or not isinstance(self.p_wrong, (int, float))
                or not 0.0 <= self.p_wrong < 0.5):
            raise ObservationError(f'p_wrong: expected a probability in [0, 0.5), got {self.p_wrong!r}')
        object.__setattr__(self, 'p_wrong', float(self.p_wrong))
        if not isinstance(self.positions, Mapping):
            raise ObservationError(f'positions: expected a mapping of joint name to position, '
                                   f'got {type(self.positions).__name__}')
        positions: dict[str, float] = {}
        for name, value in self.positions.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ObservationError(f'positions.{name}: expected a finite number, got {value!r}')
            positions[str(name)] = float(value)
        object.__setattr__(self, 'positions', positions)

    def to_dict(self) -> dict[str, Any]:
        """The JSON object of one log line."""
        data = {'step': self.step, 'index': self.index, 'joint': self.joint, 'locked': self.locked,
                'positions': dict(self.positions), 'source': self.source}
        if self.exploration:
            data['exploration'] = self.exploration
        if self.p_wrong:
            data['p_wrong'] = self.p_wrong
        return data

    def to_json(self) -> str:
        """One log line (without the newline)."""
        return json.dumps(self.to_dict(), allow_nan=False)

    @classmethod
    def from_dict(cls, data: Any) -> Observation:
        """Parse the JSON object of one log line; a missing or wrong key raises ObservationError.

        A line without "index" (written before observations had one) gets index 0; the log reader
        numbers such lines itself.
        """
        if not isinstance(data, Mapping):
            raise ObservationError(f'expected a JSON object, got {type(data).__name__}')
        missing = [key for key in _KEYS[:4] if key not in data]
        if missing:
            raise ObservationError(f'missing key {missing[0]!r}')
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ObservationError(f'unknown key {unknown[0]!r}')
        return cls(data['step'], data['joint'], data['locked'], data['positions'], data.get('source', ''),
                   data.get('exploration', ''), data.get('p_wrong', 0.0), data.get('index', 0))

    @classmethod
    def from_json(cls, line: str) -> Observation:
        """Parse one log line."""
        try:
            data = json.loads(line)
        except json.JSONDecodeError as exc:
            raise ObservationError(f'not valid JSON: {exc}') from exc
        return cls.from_dict(data)


def observation_identity(observation: Identified) -> Identity:
    """What makes an observation one and not another: (exploration, step, index); a second one is a copy."""
    return str(observation.exploration), int(observation.step), int(observation.index)


def resume_point(observations: Sequence[Observation], exploration: str = '',
                 cleared: Iterable[Identity] = ()) -> int | None:
    """The first step still to do after `observations` of this exploration and the `cleared` identities a
    reset took (their step numbers are used: reusing one would be refused); None: nothing done, sweep first."""
    steps = [step for expl, step, _ in (*(observation_identity(o) for o in observations), *cleared)
             if not exploration or expl in ('', exploration)]
    return max(steps) + 1 if steps else None


def format_identity(observation: Identified) -> str:
    """`exploration/step/index`: how the reset ledger, log lines and progress name an observation."""
    return f'{observation.exploration}/{observation.step}/{observation.index}'


def failed_motion_observation(step: int, moved_joint: str, start: Mapping[str, float]) -> Observation:
    """A motion whose moved joint did not move: that joint was locked at the configuration it started from."""
    return Observation(step, moved_joint, True, start, FAILED_MOTION)


def reached_motion_observation(step: int, moved_joint: str, start: Mapping[str, float]) -> Observation:
    """A motion that reached its target: its one moved joint was free at the configuration it started from."""
    return Observation(step, moved_joint, False, start, REACHED_MOTION)


def sweep_observation(joint: str, moved: bool, start: Mapping[str, float]) -> Observation:
    """What the initial F/T sweep of `joint` showed: it moved (unlocked) or not (locked) where it started.

    Without it the first query of a joint scores zero under MaxCE (with no observation every
    hypothesis predicts the same), so a joint that never fails a motion would never be queried.
    """
    return Observation(0, joint, not moved, start, SWEEP)


# The log functions moved to jointdep_core.observation_log; these names keep old imports working.
_MOVED = ('ObservationLog', 'append_observations', 'read_observation_log')


def __getattr__(name: str) -> Any:
    """The moved log names, imported from jointdep_core.observation_log on first use."""
    if name in _MOVED:
        from jointdep_core import observation_log
        return getattr(observation_log, name)
    raise AttributeError(f'module {__name__!r} has no attribute {name!r}')
