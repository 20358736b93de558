"""The batch experiment: a small run of every configuration, its summary, reproducibility and resumption."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy import stats

from jointdep_core.belief import Belief
from jointdep_core.explorer import Explorer, ExplorerSettings
from jointdep_core.world import random_environment
from jointdep_ros.cli import experiment as experiment_verb

from jointdep_sim.experiment.configuration import STRATEGIES, parse_configurations, profile_seed
from jointdep_sim.experiment.driver import SimulationDriver
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.runner import run_experiment
from jointdep_sim.experiment.summary import markdown_table
from jointdep_sim.simulation import Simulation

ENVS = range(2)       # two: the fewest a t interval needs, and the run is a third shorter
ACTIONS = 8
CONFIGURATIONS = parse_configurations(STRATEGIES, 'both')
THREE_BOLTS = '''
name: three_bolts
joints:
  bolt0: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.4, 0.1, 0.0], object: box}
  bolt1: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.5, 0.3, 0.0], object: box}
  bolt2: {type: revolute, lower: 0.0, upper: 3.1416, position: [0.5, 0.5, 0.0], object: box}
locks:
  - {slave: bolt1, master: bolt0, free_when: [[2.7925, 3.1416]]}
'''


def _lines(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text(encoding='utf-8').splitlines()]


@pytest.fixture(scope='module')
def small_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """2 environments x 8 actions x all eight configurations, two worker processes."""
    out = tmp_path_factory.mktemp('small') / 'run'
    run_experiment(out=out, envs=ENVS, configurations=CONFIGURATIONS, seed=0, actions=ACTIONS, jobs=2)
    return out


def test_small_run_summary_matches_means_and_t_intervals_recomputed_from_episodes(small_run: Path) -> None:
    lines = _lines(small_run / 'episodes.jsonl')
    assert len(lines) == len(ENVS) * len(CONFIGURATIONS) * (ACTIONS + 1)
    summary = json.loads((small_run / 'summary.json').read_text(encoding='utf-8'))
    assert summary['envs'] == len(ENVS) and summary['actions'] == ACTIONS
    assert list(summary['configurations']) == [c.label for c in CONFIGURATIONS]
    quantile = stats.t.ppf(0.995, len(ENVS) - 1)
    for configuration in CONFIGURATIONS:
        data = summary['configurations'][configuration.label]
        for key, field in (('correct', 'correct'), ('entropy', 'entropy_sum')):
            table = np.zeros((len(ENVS), ACTIONS + 1))
            for line in lines:
                if line['strategy'] == configuration.strategy and line['cpd'] == configuration.cpd:
                    table[line['env'], line['step']] = line[field]
            mean = table.mean(axis=0)
            half = quantile * table.std(axis=0, ddof=1) / np.sqrt(len(ENVS))
            np.testing.assert_allclose(data[f'{key}_mean'], mean, rtol=0, atol=1e-12)
            np.testing.assert_allclose(data[f'{key}_ci99'], np.stack([mean - half, mean + half], axis=1),
                                       rtol=0, atol=1e-12)
    assert (small_run / 'fig5.png').stat().st_size > 10_000


def test_small_run_steps_are_consistent_with_the_worlds_ground_truth(small_run: Path) -> None:
    for line in _lines(small_run / 'episodes.jsonl'):
        assert 0 <= line['correct'] <= 6
        assert line['entropy_sum'] >= 0.0
        if line['step'] == 0:
            # after the sweep: the three masters, seen free, are independent; a slave seen locked is correct
            # when the distance prior already points at its master
            assert 3 <= line['correct'] <= 6
        else:
            assert line['query'] in line['positions']


def test_table_shows_the_reached_action_counts(small_run: Path) -> None:
    summary = json.loads((small_run / 'summary.json').read_text(encoding='utf-8'))
    table = markdown_table(summary).splitlines()
    assert table[0] == '| configuration | 5 actions | 8 actions |'
    assert len(table) == 2 + len(CONFIGURATIONS)
    mean = summary['configurations']['maxce+cpd']['correct_mean'][5]
    assert table[2].startswith(f'| maxce+cpd | {mean:.2f} |')      # two environments: no interval


def test_same_seeds_give_identical_episodes_whatever_the_jobs(small_run: Path, tmp_path: Path) -> None:
    again = tmp_path / 'again'
    run_experiment(out=again, envs=[1], configurations=CONFIGURATIONS[:2], seed=0, actions=ACTIONS, jobs=1,
                   figure=False)
    chosen = {(c.strategy, c.cpd) for c in CONFIGURATIONS[:2]}
    first = [line for line in _lines(small_run / 'episodes.jsonl')
             if line['env'] == 1 and (line['strategy'], line['cpd']) in chosen]
    assert len(first) == 2 * (ACTIONS + 1)
    assert _lines(again / 'episodes.jsonl') == first


def test_resume_keeps_finished_episodes_and_runs_only_the_missing_ones(small_run: Path, tmp_path: Path) -> None:
    resumed = tmp_path / 'resumed'
    shutil.copytree(small_run, resumed)
    lines = (resumed / 'episodes.jsonl').read_text(encoding='utf-8').splitlines(keepends=True)
    per_episode = ACTIONS + 1
    # keep four whole episodes, then half an episode and a line cut off mid-write
    kept = lines[:4 * per_episode]
    (resumed / 'episodes.jsonl').write_text(''.join(kept + lines[4 * per_episode:4 * per_episode + 4])
                                            + lines[4 * per_episode + 4][:10], encoding='utf-8')
    result = run_experiment(out=resumed, envs=[0], configurations=CONFIGURATIONS[:5], seed=0,
                            actions=ACTIONS, jobs=1, figure=False)
    assert result.new_episodes == 1
    assert _lines(resumed / 'episodes.jsonl')[:5 * per_episode] == [json.loads(x) for x in lines[:5 * per_episode]]
    assert len(_lines(resumed / 'episodes.jsonl')) == 5 * per_episode


def test_an_output_directory_of_another_run_is_refused(small_run: Path, tmp_path: Path) -> None:
    other = tmp_path / 'other'
    shutil.copytree(small_run, other)
    with pytest.raises(ExperimentError, match=r"run\.json: holds a run with \{'seed': 0, 'actions': 8, 'world': "
                                              r"'random', 'runner': 'batch', 'max_masters': 2\}"):
        run_experiment(out=other, envs=ENVS, configurations=CONFIGURATIONS, seed=1, actions=ACTIONS, jobs=1)


@pytest.mark.parametrize(('strategies', 'cpd', 'message'), [
    (['maxce', 'greedy'], 'both', r"strategy 'greedy': expected one of maxce, entropy, random, maxce-ce"),
    (['maxce'], 'sometimes', r"cpd 'sometimes': expected one of both, on, off"),
    ([], 'on', r'strategies: need at least one'),
])
def test_bad_configurations_are_named(strategies: list[str], cpd: str, message: str) -> None:
    with pytest.raises(ExperimentError, match=message):
        parse_configurations(strategies, cpd)


@pytest.mark.parametrize(('settings', 'message'), [
    ({'actions': 0}, r'actions: need at least 1, got 0'),
    ({'envs': []}, r'envs: need at least one environment'),
    ({'jobs': 0}, r'jobs: need at least 1, got 0'),
])
def test_bad_run_settings_are_named(tmp_path: Path, settings: dict[str, Any], message: str) -> None:
    arguments: dict[str, Any] = {'out': tmp_path, 'envs': [0], 'configurations': CONFIGURATIONS[:1], 'seed': 0,
                                 'actions': 2, 'jobs': 1, **settings}
    with pytest.raises(ExperimentError, match=message):
        run_experiment(**arguments)


def test_sweep_line_names_exactly_the_joints_unlocked_at_the_start(small_run: Path) -> None:
    for line in _lines(small_run / 'episodes.jsonl'):
        if line['step'] == 0:
            world = random_environment(line['env'])
            start = {joint.name: joint.lower for joint in world.joints}
            assert set(line['swept']) == {name for name in world.names if not world.is_locked(name, start)}


def test_sweep_learns_borders_at_both_ends_of_every_free_window_of_a_swept_master() -> None:
    world = random_environment(0)
    simulation = Simulation(world, seed=profile_seed(0, 0))
    belief = Belief(world)
    settings = ExplorerSettings(actions=0, seed=(0,))
    with simulation:
        SimulationDriver(world, simulation, belief).run(Explorer(world, settings))
    start = {joint.name: joint.lower for joint in world.joints}
    checked = 0
    for lock in world.locks:
        if world.is_locked(lock.master, start):
            continue
        segmentation = belief.segmentation(lock.master)
        for end in lock.free_when[0]:
            if world.joint(lock.master).lower < end < world.joint(lock.master).upper:
                near = segmentation.bin_of(np.array([end - 0.035, end + 0.035]))
                assert segmentation.border_probability[near[0]:near[1] + 1].max() > 0.9, (lock.master, end)
                checked += 1
    assert checked >= 2


def test_command_reports_a_bad_strategy_and_exits_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    parser = argparse.ArgumentParser()
    experiment_verb.add_arguments(parser)
    code = experiment_verb.main(parser.parse_args(['--strategies', 'maxce,greedy', '--out', str(tmp_path / 'x')]))
    assert code == 1
    expected = "jointdep experiment: strategy 'greedy': expected one of maxce, entropy, random, maxce-ce"
    assert expected in capsys.readouterr().err
    assert not (tmp_path / 'x').exists()


def test_command_passes_max_masters_to_every_episode(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    experiment_verb.add_arguments(parser)
    world = tmp_path / 'three.yaml'
    world.write_text(THREE_BOLTS, encoding='utf-8')
    entropy = {}
    for masters in (1, 2):
        out = tmp_path / f'masters{masters}'
        code = experiment_verb.main(parser.parse_args(['--world', str(world), '--seeds', '1', '--actions', '1',
                                                       '--strategies', 'maxce',
                                                       '--cpd', 'off', '--max-masters', str(masters), '--jobs', '1',
                                                       '--no-figure', '--out', str(out)]))
        assert code == 0
        assert json.loads((out / 'run.json').read_text())['max_masters'] == masters
        entropy[masters] = [line['entropy_sum'] for line in _lines(out / 'episodes.jsonl') if line['step'] == 0]
    # three joints: pairs of masters change the prior, so the belief after the sweep differs
    assert len(entropy[1]) == len(entropy[2]) == 1 and entropy[1] != pytest.approx(entropy[2])
