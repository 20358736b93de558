"""What one episode runs: a strategy with or without change points, its label and its seeds."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['CPD_CHOICES', 'STRATEGIES', 'Configuration', 'parse_configurations', 'profile_seed',
           'strategy_seed']

# Order fixes seeds, file order and table order; never reorder, only append.
STRATEGIES = ('maxce', 'entropy', 'random', 'maxce-ce')
CPD_CHOICES = {'both': (True, False), 'on': (True,), 'off': (False,)}
_PROFILE_TAG = 0x5EE9       # separates the sweep's seed from every configuration's seed


@dataclass(frozen=True, order=True)
class Configuration:
    """A strategy (`maxce`, `entropy`, `random`, `maxce-ce`) with change points (`cpd`) or the baseline."""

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


def strategy_seed(seed: int, env: int, configuration: Configuration) -> tuple[int, ...]:
    """The entropy of the episode's explorer: (seed, environment seed, configuration rank)."""
    strategy, cpd = configuration.rank
    return (seed, env, strategy, cpd)


def profile_seed(seed: int, env: int) -> int:
    """Simulation seed of the environment's sweep and of every episode's start (shared by all configurations)."""
    return int(np.random.SeedSequence([seed, env, _PROFILE_TAG]).generate_state(1)[0])
