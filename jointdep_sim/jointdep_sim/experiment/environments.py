"""The worlds of an experiment's episodes: the paper's random environments, random lockboxes, or one world."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from jointdep_core.lockbox import JOINTS_RANGE, Layout, LockboxSpec, Topology, lockbox
from jointdep_core.world import random_environment
from jointdep_core.world_types import World

from jointdep_sim.experiment.errors import ExperimentError

__all__ = ['Environments', 'Lockboxes', 'OneWorld', 'RandomEnvironments']

_JOINTS_TAG = 0x10CC      # separates the draw of a lockbox's joint count from its seed's other uses


@dataclass(frozen=True)
class RandomEnvironments:
    """Episode `env` runs in the paper's random environment `random_env` (Sec. IV-B)."""

    @property
    def label(self) -> str:
        """What run.json and summary.json record as the world."""
        return 'random'

    def world(self, env: int) -> World:
        """The world of episode `env`."""
        return random_environment(env)


@dataclass(frozen=True)
class Lockboxes:
    """Episode `env` runs in lockbox `env` with a joint count drawn from `joints` (inclusive) by its seed."""

    joints: tuple[int, int] = JOINTS_RANGE
    topology: Topology = Topology.MIXED
    layout: Layout = Layout.MIXED

    def __post_init__(self) -> None:
        """Refuse joint counts the generator cannot make, naming them."""
        low, high = self.joints
        if not JOINTS_RANGE[0] <= low <= high <= JOINTS_RANGE[1]:
            raise ExperimentError(f'--joints: need counts from {JOINTS_RANGE[0]} to {JOINTS_RANGE[1]}, '
                                  f'low <= high, got {low}-{high}')

    @property
    def label(self) -> str:
        """What run.json and summary.json record as the world."""
        low, high = self.joints
        return f'lockboxes {low}-{high} joints, {self.topology.value} topology, {self.layout.value} layout'

    def spec(self, env: int) -> LockboxSpec:
        """The lockbox of episode `env` (its name is in the world it gives)."""
        low, high = self.joints
        count = low if low == high else int(np.random.default_rng([env, low, high, _JOINTS_TAG]).integers(
            low, high + 1))
        return LockboxSpec(env, count, self.topology, self.layout)

    def world(self, env: int) -> World:
        """The world of episode `env`."""
        return lockbox(self.spec(env))


@dataclass(frozen=True)
class OneWorld:
    """Every episode runs in `world`, each with its own simulation seed."""

    world_: World

    @property
    def label(self) -> str:
        """What run.json and summary.json record as the world."""
        return self.world_.name

    def world(self, env: int) -> World:
        """The world of episode `env`."""
        return self.world_


Environments = RandomEnvironments | Lockboxes | OneWorld
