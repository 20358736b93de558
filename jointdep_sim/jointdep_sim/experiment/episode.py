"""One exploration episode in the simulation: the initial F/T sweep, then choose / move / query / update.

The sweep of an environment (every joint that can move, full range and back, turned into border
probabilities by change-point detection) depends only on (seed, environment) and is shared by
all configurations; each episode then starts from a freshly reset simulation with the same seed,
so its lines depend only on (seed, environment, configuration). The sweep also shows, for every
joint, whether it moved at the start configuration: one locking observation per joint before the
first action (step 0 still shows the prior: a single observation cannot favour any hypothesis).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from jointdep_core.belief import Belief, classification_correct
from jointdep_core.observations import Observation, failed_motion_observation, sweep_observation
from jointdep_core.segments import Segmentation
from jointdep_core.strategies import DEFAULT_CANDIDATES, choose_action
from jointdep_core.world import random_environment

from jointdep_sim.experiment.configuration import Configuration, profile_seed, strategy_generator
from jointdep_sim.experiment.segmentation import segment_profile
from jointdep_sim.simulation import Simulation

__all__ = ['EnvironmentSweep', 'Episode', 'episode_lines', 'run_episode', 'sweep_environment', 'sweep_observations']

SOURCE = 'sim'
_STRATEGY = {'maxce': ('maxce', 'kl'), 'entropy': ('entropy', 'kl'), 'random': ('random', 'kl'),
             'maxce-ce': ('maxce', 'cross_entropy')}


@dataclass(frozen=True)
class EnvironmentSweep:
    """The initial sweep of one environment: border probabilities of every joint that could move."""

    env: int
    segmentations: Mapping[str, Segmentation]
    swept: tuple[str, ...]
    seconds: Mapping[str, float]

    def timing(self) -> dict[str, Any]:
        """Its line of timings.jsonl."""
        return {'kind': 'sweep', 'env': self.env, 'seconds': dict(self.seconds)}


@dataclass(frozen=True)
class Episode:
    """What one episode recorded: a line per step (index 0: after the sweep, before any action) and its time."""

    env: int
    configuration: Configuration
    steps: tuple[dict[str, Any], ...]
    seconds: Mapping[str, float] = field(default_factory=dict)

    def timing(self) -> dict[str, Any]:
        """Its line of timings.jsonl (not part of episodes.jsonl, which must not depend on the machine)."""
        return {'kind': 'episode', 'env': self.env, 'configuration': self.configuration.label,
                'seconds': dict(self.seconds)}


def sweep_environment(env: int, *, seed: int) -> EnvironmentSweep:
    """Sweep every joint of environment `env` that moves from the start configuration, detect its borders."""
    world = random_environment(env)
    clock = _Clock()
    segmentations: dict[str, Segmentation] = {}
    with clock('simulation'):
        simulation = Simulation(world, seed=profile_seed(seed, env))
    try:
        for joint in world.joints:
            with clock('simulation'):
                profile = simulation.sweep(joint.name)
            if profile.reached:
                with clock('changepoints'):
                    segmentations[joint.name] = segment_profile(joint, profile)
    finally:
        simulation.close()
    return EnvironmentSweep(env, segmentations, tuple(segmentations), clock.seconds)


def run_episode(env: int, configuration: Configuration, *, seed: int, actions: int, sweep: EnvironmentSweep,
                candidates: int = DEFAULT_CANDIDATES) -> Episode:
    """`actions` steps of `configuration` in environment `env`, starting after `sweep`."""
    world = random_environment(env)
    truth = world.truth()
    rng = strategy_generator(seed, env, configuration)
    strategy, objective = _STRATEGY[configuration.strategy]
    clock = _Clock()
    with clock('simulation'):
        simulation = Simulation(world, seed=profile_seed(seed, env))
    try:
        with clock('inference'):
            belief = Belief(world, segmentations=sweep.segmentations, use_changepoints=configuration.cpd)
            belief.extend(sweep_observations(world.names, sweep.swept, simulation.configuration()))
            steps = [_state_line(belief, truth, 0) | {'swept': list(sweep.swept)}]
        for step in range(1, actions + 1):
            start = simulation.configuration()
            with clock('inference'):
                action = choose_action(belief, start, strategy=strategy, rng=rng, candidates=candidates,
                                       objective=objective)
            with clock('simulation'):
                moved = simulation.move({name: action.target[name] for name in action.moved})
                reached = simulation.configuration()
                locked = simulation.locked(action.query_joint)
            with clock('inference'):
                failed = _failed_joint(action.moved, moved.reached)
                if failed is not None:
                    belief.add(failed_motion_observation(step, failed, start))
                belief.add(Observation(step, action.query_joint, locked, reached, SOURCE))
                steps.append(_state_line(belief, truth, step) | {
                    'moved': list(action.moved), 'target': [action.target[name] for name in action.moved],
                    'reached': moved.reached, 'failed_motion': failed, 'query': action.query_joint,
                    'locked': locked, 'score': action.score, 'positions': reached})
    finally:
        simulation.close()
    return Episode(env, configuration, tuple(steps), clock.seconds)


def sweep_observations(names: tuple[str, ...], swept: tuple[str, ...],
                       start: Mapping[str, float]) -> list[Observation]:
    """What the sweep showed about every joint at the start (see `sweep_observation`)."""
    return [sweep_observation(name, name in swept, start) for name in names]


def episode_lines(episode: Episode) -> list[dict[str, Any]]:
    """The episodes.jsonl lines of an episode: every step line with the episode's key in front."""
    key = {'env': episode.env, 'configuration': episode.configuration.label,
           'strategy': episode.configuration.strategy, 'cpd': episode.configuration.cpd}
    return [key | line for line in episode.steps]


def _failed_joint(moved: tuple[str, ...], reached: bool) -> str | None:
    """The joint a one-joint motion that did not reach its target shows to be locked at the start."""
    if reached or len(moved) != 1:
        return None
    return moved[0]


def _state_line(belief: Belief, truth: Mapping[str, str | None], step: int) -> dict[str, Any]:
    """Step number, correctly classified joints and entropy sum of the belief now."""
    return {'step': step, 'correct': classification_correct(belief, truth), 'entropy_sum': belief.entropy_sum()}


class _Clock:
    """Wall seconds per phase, accumulated over `with clock(phase):` blocks."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}
        self._phase = ''
        self._started = 0.0

    def __call__(self, phase: str) -> _Clock:
        self._phase = phase
        return self

    def __enter__(self) -> None:
        self._started = time.perf_counter()

    def __exit__(self, *exc: object) -> None:
        self.seconds[self._phase] = self.seconds.get(self._phase, 0.0) + time.perf_counter() - self._started
