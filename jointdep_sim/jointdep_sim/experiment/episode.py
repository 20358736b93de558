"""One exploration episode in the simulation: the core Explorer driven in-process (see driver.py).

The episode's lines depend only on (seed, environment, configuration): the simulation is seeded by
(seed, environment), the explorer's random stream by (seed, environment, configuration, step). Step
0's line is the belief after the initial sweep (one observation per joint: it moved or not).
With oracle settings other than the default (the probe, answer noise), the answer flips draw from
(seed, environment, configuration, a tag of their own), and each step line also holds the answer's
`p_wrong` as told to the belief.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from jointdep_core.belief import DEFAULT_MAX_MASTERS, Belief, classification_correct
from jointdep_core.explorer import Explorer, ExplorerSettings, Record
from jointdep_core.measures import opened_joints, truth_kl
from jointdep_core.strategies import DEFAULT_CANDIDATES
from jointdep_core.world import random_environment
from jointdep_core.world_types import World

import numpy as np

from jointdep_sim.experiment.configuration import (Configuration, OracleSettings, noise_seed, profile_seed,
                                                   strategy_seed)
from jointdep_sim.experiment.driver import SimulationDriver
from jointdep_sim.simulation import Simulation

__all__ = ['Episode', 'episode_lines', 'episode_settings', 'run_episode', 'step_fields', 'step_head']

SOURCE = 'sim'
_STRATEGY = {'maxce': ('maxce', 'kl'), 'entropy': ('entropy', 'kl'), 'random': ('random', 'kl'),
             'maxce-ce': ('maxce', 'cross_entropy'), 'maxce-plan': ('maxce-plan', 'kl')}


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


def episode_settings(env: int, configuration: Configuration, *, seed: int, actions: int,
                     candidates: int = DEFAULT_CANDIDATES, exploration: str = '',
                     source: str = SOURCE) -> ExplorerSettings:
    """The explorer settings of one episode: what the batch and the graph runner both run."""
    strategy, objective = _STRATEGY[configuration.strategy]
    return ExplorerSettings(strategy=strategy, objective=objective, actions=actions, candidates=candidates,
                            seed=(strategy_seed(seed, env, configuration),), learn_borders=configuration.cpd,
                            source=source, exploration=exploration)


def step_head(*, step: int, joints: int, correct: int, entropy_sum: float, kl_sum: float) -> dict[str, Any]:
    """The first keys of every episodes.jsonl step line (the batch and the graph runner both write them so)."""
    return {'step': step, 'joints': joints, 'correct': correct, 'entropy_sum': entropy_sum, 'kl_sum': kl_sum}


def step_fields(*, moved: Sequence[str], target: Mapping[str, float], outcome: str | None,
                failed_motion: str | None, query: str | None, locked: bool | None, score: float | None,
                positions: Mapping[str, float], plan: Sequence[Sequence[Any]]) -> dict[str, Any]:
    """What a step after the sweep did, as its step line holds it (the batch and the graph runner both write it so).

    `target` [rad or m] may hold every joint; the line keeps the moved joints' targets, in `moved`'s order.
    `outcome`: a MotionOutcome label (None: nothing moved); `plan`: the (joint, target) motions planned after
    this one. Followed by `opened`, the last key of every step line.
    """
    return {'moved': list(moved), 'target': [float(target[name]) for name in moved], 'outcome': outcome,
            'failed_motion': failed_motion, 'query': query, 'locked': locked, 'score': score,
            'positions': dict(positions), 'plan': [[joint, float(value)] for joint, value in plan]}


def run_episode(env: int, configuration: Configuration, *, seed: int, actions: int,
                candidates: int = DEFAULT_CANDIDATES, world: World | None = None,
                oracle: OracleSettings | None = None, max_masters: int = DEFAULT_MAX_MASTERS) -> Episode:
    """`actions` steps of `configuration` in `world` (default: random environment `env`), after the sweep."""
    world = world if world is not None else random_environment(env)
    oracle = oracle if oracle is not None else OracleSettings()
    truth = world.truth()
    labels = world.truth_labels()
    steps: list[dict[str, Any]] = []
    swept: list[str] = []
    reached = [{joint.name: joint.lower for joint in world.joints}]

    def record(command: Record, belief: Belief) -> None:
        line = step_head(step=0 if command.report is None else command.report.step, joints=len(world.joints),
                         correct=classification_correct(belief, truth), entropy_sum=belief.entropy_sum(),
                         kl_sum=truth_kl(belief.posteriors(), labels))
        report = command.report
        if report is None:
            swept.extend(o.joint for o in command.observations if not o.locked)
            line['swept'] = list(swept)
        else:
            reached.append(report.positions)
            action = report.action
            line |= step_fields(moved=action.moved if action else (), target=action.target if action else {},
                                outcome=report.outcome.label if report.outcome is not None else None,
                                failed_motion=report.failed_motion, query=report.query,
                                locked=report.locked, score=action.score if action else None,
                                positions=report.positions, plan=action.plan if action else ())
            if not oracle.default:
                answers = [o.p_wrong for o in command.observations if o.joint == report.query and o.step == report.step
                           and o.source == oracle.kind.value]
                line['p_wrong'] = answers[-1] if answers else None
        line['opened'] = opened_joints(world, swept, reached)[-1]
        steps.append(line)

    with Simulation(world, seed=profile_seed(seed, env)) as simulation:
        belief = Belief(world, use_changepoints=configuration.cpd, max_masters=max_masters)
        noise = np.random.default_rng(np.random.SeedSequence(noise_seed(seed, env, configuration)))
        driver = SimulationDriver(world, simulation, belief, on_record=record, oracle=oracle, noise=noise)
        driver.run(Explorer(world, episode_settings(env, configuration, seed=seed, actions=actions,
                                                    candidates=candidates, source=oracle.kind.value)))
    return Episode(env, configuration, tuple(steps), driver.seconds)


def episode_lines(episode: Episode) -> list[dict[str, Any]]:
    """The episodes.jsonl lines of an episode: every step line with the episode's key in front."""
    key = {'env': episode.env, 'configuration': episode.configuration.label,
           'strategy': episode.configuration.strategy, 'cpd': episode.configuration.cpd}
    return [key | line for line in episode.steps]
