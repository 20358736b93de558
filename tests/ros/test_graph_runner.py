"""The node graph runs the core Explorer: it matches the batch runner and gives the same run every time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from jointdep_core.belief import Belief
from jointdep_core.explorer import Explorer, Record
from jointdep_core.world import load_world, random_environment
from jointdep_core.world_types import World
from jointdep_ros.graph_episode import graph_record, run_graph_episode
from jointdep_sim.experiment.configuration import Configuration, profile_seed
from jointdep_sim.experiment.driver import SimulationDriver
from jointdep_sim.experiment.episode import episode_settings, run_episode
from jointdep_sim.simulation import Simulation

MAXCE = Configuration('maxce', True)
PLAN = Configuration('maxce-plan', True)
POSITION_TOLERANCE = 1e-6     # [rad, m; also nat] floats the two runners compute apart (positions through DDS)
LOCKBOX_ACTIONS = 20     # enough for a few failed motions and blocked queries on the chain
LOCKBOX = '''
name: chain_of_five
joints:
  bolt0: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.42, 0.08, 0.0], object: box,
          feedback: [{from: 2.7925, to: 3.1416, friction: 0.3}]}
  bolt1: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.48, 0.28, 0.0], object: box,
          feedback: [{from: 2.7925, to: 3.1416, friction: 0.3}]}
  bolt2: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.48, 0.46, 0.0], object: box,
          feedback: [{from: 2.7925, to: 3.1416, friction: 0.3}]}
  bolt3: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.28, 0.46, 0.0], object: box,
          feedback: [{from: 2.7925, to: 3.1416, friction: 0.3}]}
  bolt4: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.15, 0.49, 0.0], object: box}
locks:
  - {slave: bolt1, master: bolt0, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt2, master: bolt1, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt3, master: bolt2, free_when: [[2.7925, 3.1416]]}
  - {slave: bolt4, master: bolt3, free_when: [[2.7925, 3.1416]]}
'''


def batch_run(world: World, env: int, actions: int) -> list[dict[str, Any]]:
    """Per step of the batch runner: the query, its answer, the reached positions and every posterior."""
    steps: list[dict[str, Any]] = []

    def record(command: Record, belief: Belief) -> None:
        if command.report is not None:
            steps.append({'query': command.report.query, 'locked': command.report.locked,
                          'positions': command.report.positions, 'belief': belief.posteriors()})

    with Simulation(world, seed=profile_seed(0, env)) as simulation:
        belief = Belief(world, use_changepoints=True)
        SimulationDriver(world, simulation, belief, on_record=record).run(
            Explorer(world, episode_settings(env, MAXCE, seed=0, actions=actions)))
    return steps


def graph_run(world: World, env: int, actions: int, tmp_path: Path) -> list[dict[str, Any]]:
    """The same per-step facts from an episode through the node graph."""
    record = graph_record(env, MAXCE, seed=0, actions=actions, world=world, run_root=tmp_path)
    return [{'query': s['query_joint'], 'locked': s['locked'], 'positions': s['reached'], 'belief': s['belief']}
            for s in record['steps']]


def gap(first: dict[str, dict[str, float]], second: dict[str, dict[str, float]]) -> float:
    """The largest difference of any posterior probability between two beliefs."""
    return max(abs(first[j][c] - second[j].get(c, 0.0)) for j in first for c in first[j])


def test_batch_and_graph_runners_take_the_same_first_action_and_agree_on_the_belief(ros_env, tmp_path: Path) -> None:
    world = load_world('pr2_cabinet')
    batch = batch_run(world, 0, 10)
    graph = graph_run(world, 0, 10, tmp_path)
    assert len(batch) == len(graph) == 10
    assert graph[0]['query'] == batch[0]['query']
    assert graph[0]['positions'] == pytest.approx(batch[0]['positions'], abs=POSITION_TOLERANCE)
    gaps = [gap(b['belief'], g['belief']) for b, g in zip(batch, graph)]
    print('largest posterior difference per step:', [f'{g:.4f}' for g in gaps])
    assert max(gaps) <= 0.05


@pytest.mark.parametrize(('world_source', 'actions'), [('pr2_cabinet', 6), ('random_1', 6)])
def test_the_same_graph_run_twice_gives_the_same_actions_and_belief(ros_env, tmp_path: Path,
                                                                    world_source: str, actions: int) -> None:
    world = random_environment(1) if world_source == 'random_1' else load_world(world_source)
    runs = [graph_run(world, 1, actions, tmp_path) for _ in range(2)]
    assert len(runs[0]) == actions
    for run in runs[1:]:
        assert [s['query'] for s in run] == [s['query'] for s in runs[0]]
        for step, first in zip(run, runs[0]):
            assert step['positions'] == pytest.approx(first['positions'], abs=1e-9)
        assert gap(run[-1]['belief'], runs[0][-1]['belief']) <= 1e-9


def same(first: Any, second: Any, tolerance: float) -> bool:
    """Whether two step-line values are equal, floats within `tolerance`, lists and dicts element for element."""
    if isinstance(first, float) or isinstance(second, float):
        return isinstance(first, (int, float)) and isinstance(second, (int, float)) and abs(first - second) <= tolerance
    if isinstance(first, (list, tuple)) and isinstance(second, (list, tuple)):
        return len(first) == len(second) and all(same(a, b, tolerance) for a, b in zip(first, second))
    if isinstance(first, dict) and isinstance(second, dict):
        return first.keys() == second.keys() and all(same(first[k], second[k], tolerance) for k in first)
    return first == second


@pytest.mark.parametrize(('configuration', 'env'), [(MAXCE, 0), (MAXCE, 1), (PLAN, 0)],
                         ids=['maxce-0', 'maxce-1', 'maxce-plan-0'])
def test_the_graph_runner_writes_the_batch_runners_step_lines_on_a_lockbox_chain(
        ros_env, tmp_path: Path, configuration: Configuration, env: int) -> None:
    path = tmp_path / 'chain.yaml'
    path.write_text(LOCKBOX, encoding='utf-8')
    world = load_world(str(path))
    batch = run_episode(env, configuration, seed=0, actions=LOCKBOX_ACTIONS, world=world).steps
    graph = run_graph_episode(env, configuration, seed=0, actions=LOCKBOX_ACTIONS, world=world,
                              run_root=tmp_path).steps
    assert len(graph) == len(batch) == LOCKBOX_ACTIONS + 1
    for mine, theirs in zip(graph, batch):
        assert mine.keys() == theirs.keys(), f'step {theirs["step"]}'
        differing = {k: (mine[k], theirs[k]) for k in theirs if not same(mine[k], theirs[k], POSITION_TOLERANCE)}
        assert not differing, f'step {theirs["step"]}: (graph, batch) {differing}'
    planned = sum(bool(line.get('plan')) for line in batch)
    print(f'{configuration.label} episode {env}: {batch[-1]["correct"]} of 5 correct after {LOCKBOX_ACTIONS} '
          f'actions, {planned} steps with a plan, both runners')
