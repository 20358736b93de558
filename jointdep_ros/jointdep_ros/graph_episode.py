"""The experiment's graph runner: one episode through the real node graph (processes, DDS, simulated time).

Each episode is a `jointdep explore` run in its own namespace with the episode's world, simulation
seed and explorer seed (the batch runner's, see jointdep_sim.experiment), and its record becomes the
same step lines as the batch runner's, so both write the same summary.json and figure.
"""

from __future__ import annotations

import io
import tempfile
import time
import uuid
from pathlib import Path
from typing import Any

from jointdep_core.belief import DEFAULT_MAX_MASTERS
from jointdep_core.measures import opened_joints, truth_kl
from jointdep_core.world import random_environment
from jointdep_core.world_types import World
from jointdep_sim.experiment.configuration import Configuration, profile_seed
from jointdep_sim.experiment.episode import Episode, episode_settings, step_fields, step_head

from jointdep_ros.explore_run import Exploration, ExploreSettings

__all__ = ['GRAPH_RATE', 'graph_record', 'run_graph_episode', 'step_lines']

GRAPH_RATE = 10.0         # simulated seconds per wall second of a graph episode
EPISODE_TIMEOUT = 900.0   # [s] wall


def run_graph_episode(env: int, configuration: Configuration, *, seed: int, actions: int,
                      world: World | None = None, rate: float = GRAPH_RATE, run_root: Path | None = None,
                      max_masters: int = DEFAULT_MAX_MASTERS) -> Episode:
    """`actions` steps of `configuration` in `world` (default: random environment `env`) through the node graph."""
    started = time.monotonic()
    world = world if world is not None else random_environment(env)
    record = graph_record(env, configuration, seed=seed, actions=actions, world=world, rate=rate, run_root=run_root,
                          max_masters=max_masters)
    return Episode(env, configuration, tuple(step_lines(record, world)), {'graph': time.monotonic() - started})


def graph_record(env: int, configuration: Configuration, *, seed: int, actions: int, world: World | None = None,
                 rate: float = GRAPH_RATE, run_root: Path | None = None,
                 max_masters: int = DEFAULT_MAX_MASTERS) -> dict[str, Any]:
    """The `jointdep explore` record of one episode run through the node graph."""
    world = world if world is not None else random_environment(env)
    explorer = episode_settings(env, configuration, seed=seed, actions=actions)
    run_dir = Path(tempfile.mkdtemp(prefix=f'jointdep-graph-{env}-{configuration.label}-', dir=run_root))
    namespace = f'episode_{uuid.uuid4().hex[:8]}'
    settings = ExploreSettings(strategy=explorer.strategy, objective=explorer.objective,
                               use_changepoints=configuration.cpd, actions=actions, seed=explorer.seed[0],
                               candidates=explorer.candidates, oracle='sim', log=run_dir / 'observations.jsonl',
                               run_dir=run_dir, timeout=EPISODE_TIMEOUT, rate=rate,
                               sim_seed=profile_seed(seed, env), namespace=namespace,
                               exploration=namespace, max_masters=max_masters)
    exploration = Exploration(world, settings, out=io.StringIO())
    try:
        return exploration.run()
    finally:
        exploration.stop()


def step_lines(record: dict[str, Any], world: World) -> list[dict[str, Any]]:
    """The batch runner's step lines (step 0: after the sweep) from a `jointdep explore` record of `world`."""
    initial = record['initial']
    labels = world.truth_labels()
    reached = [{joint.name: joint.lower for joint in world.joints}] + [entry['reached'] for entry in record['steps']]
    opened = opened_joints(world, initial['moved_by_sweep'], reached)
    lines = [step_head(step=0, joints=len(world.joints), correct=initial['correct'],
                       entropy_sum=initial['entropy_sum'], kl_sum=truth_kl(initial['belief'], labels))
             | {'swept': list(initial['moved_by_sweep']), 'opened': opened[0]}]
    for entry, count in zip(record['steps'], opened[1:]):
        lines.append(step_head(step=entry['step'], joints=len(world.joints), correct=entry['correct'],
                               entropy_sum=entry['entropy_sum'], kl_sum=truth_kl(entry['belief'], labels))
                     | step_fields(moved=entry['moved'], target=entry['target'], outcome=entry['outcome'],
                                   failed_motion=entry['failed_motion'], query=entry['query_joint'],
                                   locked=entry['locked'], score=entry['score'], positions=entry['reached'],
                                   plan=entry['plan'])
                     | {'opened': count})
    return lines
