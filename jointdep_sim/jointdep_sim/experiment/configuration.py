"""What one episode runs: a strategy with or without change points, its label and its seeds; the oracle it asks."""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['CPD_CHOICES', 'STRATEGIES', 'Configuration', 'OracleKind', 'OracleSettings', 'noise_seed',
           'parse_configurations', 'profile_seed', 'strategy_seed']

# Order fixes seeds, file order and table order; never reorder, only append.
STRATEGIES = ('maxce', 'entropy', 'random', 'maxce-ce', 'maxce-plan')
CPD_CHOICES = {'both': (True, False), 'on': (True,), 'off': (False,)}
_PROFILE_TAG = 0x5EE9       # separates the sweep's seed from every configuration's seed
_NOISE_TAG = 0xF11B         # separates the answer flips' seed from the explorer's and the simulation's


@dataclass(frozen=True, order=True)
class Configuration:
    """A strategy (STRATEGIES) with change points (`cpd`) or the constant-border baseline."""

    strategy: str
    cpd: bool

    def __post_init__(self) -> None:
        """Reject unknown strategies so that labels and seeds are always defined."""
        if self.strategy not in STRATEGIES:
            raise ExperimentError(f'strategy {self.strategy!r}: expected one of {", ".join(STRATEGIES)}')

    @property
    def label(self) -> str:
        """`maxce+cpd`, `random-cpd`, ... as in summary.json and the figure."""
        return f'{self.strategy}{"+" if self.cpd else "-"}cpd'

    @property
    def rank(self) -> tuple[int, int]:
        """Sort key: strategy in STRATEGIES order, change points first."""
        return STRATEGIES.index(self.strategy), 0 if self.cpd else 1


def parse_configurations(strategies: Sequence[str], cpd: str) -> tuple[Configuration, ...]:
    """Every strategy crossed with the change-point settings of `cpd` (`both`, `on`, `off`), in rank order."""
    if cpd not in CPD_CHOICES:
        raise ExperimentError(f'cpd {cpd!r}: expected one of {", ".join(CPD_CHOICES)}')
    if not strategies:
        raise ExperimentError('strategies: need at least one')
    chosen = {Configuration(strategy, flag) for strategy in strategies for flag in CPD_CHOICES[cpd]}
    return tuple(sorted(chosen, key=lambda c: c.rank))


def strategy_seed(seed: int, env: int, configuration: Configuration) -> int:
    """The seed of the episode's explorer, from (seed, environment seed, configuration rank) through a SeedSequence.

    One integer, so that maxce_node's `seed` parameter can carry it.
    """
    strategy, cpd = configuration.rank
    return int(np.random.SeedSequence([seed, env, strategy, cpd]).generate_state(1)[0])


def profile_seed(seed: int, env: int) -> int:
    """Simulation seed of the environment's sweep and of every episode's start (shared by all configurations)."""
    return int(np.random.SeedSequence([seed, env, _PROFILE_TAG]).generate_state(1)[0])


class OracleKind(enum.Enum):
    """Who answers the explorer's queries in the batch runner: the simulator's ground truth, or the probe."""

    SIM = 'sim'
    PROBE = 'probe'


@dataclass(frozen=True)
class OracleSettings:
    """The oracle of every episode: `kind`, each answer flipped with `answer_noise`, told to the belief or not."""

    kind: OracleKind = OracleKind.SIM
    answer_noise: float = 0.0
    noise_model: bool = True

    def __post_init__(self) -> None:
        """Reject a flip probability the belief cannot use."""
        noise = self.answer_noise
        if isinstance(noise, bool) or not isinstance(noise, (int, float)) or not (math.isfinite(noise)
                                                                                  and 0.0 <= noise < 0.5):
            raise ExperimentError(f'answer noise: need a probability in [0, 0.5), got {noise!r}')

    @property
    def default(self) -> bool:
        """Whether these are the paper's settings (ground truth, no flips)."""
        return self.kind is OracleKind.SIM and self.answer_noise == 0.0

    @property
    def label(self) -> str:
        """What run.json records beside the runner, so runs with other oracles never share a directory."""
        if self.default:
            return ''
        noise = (f', answer noise {self.answer_noise:g} ({"told to" if self.noise_model else "hidden from"} '
                 'the belief)' if self.answer_noise > 0.0 else '')
        return f'oracle {self.kind.value}{noise}'

    def reported(self, p_wrong: float) -> float:
        """The p_wrong the belief is told for an oracle answer wrong with `p_wrong`, after the flips."""
        if not self.noise_model:
            return p_wrong
        q = self.answer_noise
        return p_wrong + q - 2.0 * p_wrong * q    # wrong iff exactly one of (the oracle, the flip) is


def noise_seed(seed: int, env: int, configuration: Configuration) -> tuple[int, ...]:
    """The entropy of the episode's answer flips: (seed, environment, configuration rank, a tag of its own)."""
    return (seed, env, *configuration.rank, _NOISE_TAG)
