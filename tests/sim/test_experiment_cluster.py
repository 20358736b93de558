"""The experiment on Ray: a two-node cluster on loopback loses a node mid-run and still gives the local episodes."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

import pytest
from ray._private import ray_constants
from ray.cluster_utils import Cluster

from jointdep_core.world_types import World
from jointdep_sim.experiment.cluster import LOOPBACK_ONLY
from jointdep_sim.experiment.configuration import Configuration, parse_configurations
from jointdep_sim.experiment.episode import Episode, run_episode
from jointdep_sim.experiment.runner import run_experiment

ENVS = range(4)
ACTIONS = 3
CONFIGURATIONS = parse_configurations(['maxce'], 'on')
EPISODE = partial(run_episode, candidates=200)
NODE = {'num_cpus': 1, 'include_dashboard': False, 'object_store_memory': 80 * 1024 ** 2}
WAIT = 120.0      # [s] wall: bound of every wait on the cluster


def _wait_for(condition: Any, what: str) -> None:
    """Poll `condition()` until true, at most WAIT seconds."""
    deadline = time.monotonic() + WAIT
    while not condition():
        if time.monotonic() > deadline:
            raise AssertionError(f'waited {WAIT} s for {what}')
        time.sleep(0.02)


def _records(out: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (out / 'episodes.jsonl').read_text(encoding='utf-8').splitlines()]


@pytest.fixture
def cluster(monkeypatch: pytest.MonkeyPatch) -> Iterator[Cluster]:
    """A Ray head and a second Ray node on this machine (loopback), one CPU each; both stopped afterwards."""
    # Ray's single-machine mode: every process, this one and those the nodes start, serves on loopback only
    monkeypatch.setenv(LOOPBACK_ONLY, '0')
    monkeypatch.setattr(ray_constants, 'ENABLE_RAY_CLUSTER', False)
    cluster = Cluster(initialize_head=True, head_node_args=NODE, shutdown_at_exit=False)
    try:
        cluster.add_node(**NODE)
        cluster.wait_for_nodes()
        yield cluster
    finally:
        cluster.shutdown()


@pytest.mark.timeout(4 * WAIT)
def test_a_node_removed_mid_run_costs_nothing_and_episodes_equal_a_local_run(cluster: Cluster,
                                                                             tmp_path: Path) -> None:
    gate = tmp_path / 'node-removed'
    out = tmp_path / 'cluster'
    worker = next(node for node in cluster.worker_nodes)

    def held_episode(env: int, configuration: Configuration, *, world: World, **settings: Any) -> Episode:
        """The last episode starts only once the node is gone, so an episode is unfinished at the removal."""
        if env == ENVS[-1]:
            deadline = time.monotonic() + WAIT
            while not gate.exists() and time.monotonic() < deadline:
                time.sleep(0.02)
        return EPISODE(env, configuration, world=world, **settings)

    def remove_after_first_episode() -> None:
        _wait_for(lambda: (out / 'episodes.jsonl').exists() and len(_records(out)) > ACTIONS, 'the first episode')
        cluster.remove_node(worker, allow_graceful=False)
        gate.touch()

    remover = threading.Thread(target=remove_after_first_episode, daemon=True)
    remover.start()
    run_experiment(out=out, envs=ENVS, configurations=CONFIGURATIONS, seed=0, actions=ACTIONS, jobs=len(ENVS),
                   figure=False, episode=held_episode, cluster=cluster.address)
    remover.join(WAIT)
    assert gate.exists() and not worker.any_processes_alive()

    local = tmp_path / 'local'
    run_experiment(out=local, envs=ENVS, configurations=CONFIGURATIONS, seed=0, actions=ACTIONS, jobs=1,
                   figure=False, episode=EPISODE)
    assert len(_records(out)) == len(ENVS) * (ACTIONS + 1)
    assert _records(out) == _records(local)


def _experiment_in_python(tmp_path: Path, before: str, *arguments: str) -> subprocess.CompletedProcess[str]:
    """`jointdep experiment` of one tiny episode in a fresh interpreter, after running `before` there."""
    script = (f'{before}\nimport argparse\nfrom jointdep_ros.cli import experiment\n'
              'parser = argparse.ArgumentParser()\nexperiment.add_arguments(parser)\n'
              f'code = experiment.main(parser.parse_args({list(arguments)!r}))\n'
              "print('ray imported' if 'ray' in sys.modules else 'ray not imported')\nsys.exit(code)\n")
    return subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, timeout=WAIT,
                          check=False, cwd=tmp_path)


TINY = ('--envs', '1', '--actions', '1', '--strategies', 'random', '--cpd', 'off', '--no-figure')


def test_a_run_without_cluster_does_not_import_ray(tmp_path: Path) -> None:
    result = _experiment_in_python(tmp_path, 'import sys', *TINY, '--jobs', '1', '--out', str(tmp_path / 'run'))
    assert result.returncode == 0, result.stderr
    assert 'ray not imported' in result.stdout


def test_cluster_without_ray_installed_says_how_to_install_it(tmp_path: Path) -> None:
    result = _experiment_in_python(tmp_path, "import sys\nsys.modules['ray'] = None", *TINY,
                                   '--cluster', 'local', '--out', str(tmp_path / 'run'))
    assert result.returncode == 1
    assert "--cluster needs Ray" in result.stderr and "ray==" in result.stderr and 'make setup' in result.stderr
    assert 'Traceback' not in result.stderr


def test_an_address_where_no_head_answers_is_refused_at_once(tmp_path: Path) -> None:
    result = _experiment_in_python(tmp_path, 'import sys', *TINY, '--cluster', '127.0.0.1:1',
                                   '--out', str(tmp_path / 'run'))
    assert result.returncode == 1
    assert '--cluster 127.0.0.1:1: no Ray head answers there' in result.stderr
    assert 'Traceback' not in result.stderr
