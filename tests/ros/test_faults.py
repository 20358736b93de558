"""Faults mid-exploration: SIGKILL one node at a time under `jointdep explore --respawn`, and `jointdep explore` itself.

Each run explores pr2_cabinet at RATE x real time for ACTIONS steps; the node is killed once the
observation log holds KILL_AT lines (an observable state, not a time). Every run must complete with
every observation in the log exactly once, the restart in its --json record, and a final belief equal
to the posterior recomputed from the log and the final borders.
"""

from __future__ import annotations

import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from jointdep_core.belief import Belief
from jointdep_core.observations import MOTION_SOURCES, SWEEP, observation_identity, read_observation_log
from jointdep_core.segments import Segmentation
from jointdep_core.world import load_world
from jointdep_node.processes import TRANSPORTS, restartable
from support import wait_until

ACTIONS = 10
# Simulated seconds per wall second: at 10 on a loaded 2-core machine the 1 kHz (wall) joint-state stream
# stalled for every Python subscriber (cpd_node and a probe alike); 4 keeps runs short and the stream flowing.
RATE = 4
KILL_AT = 5          # observation-log lines (2 of the sweep, then steps) when the node is killed
RUN_LIMIT = 300.0    # [s] generous: a run takes about a minute on a loaded 2-core machine
NODES = ('cpd_node', 'belief_node', 'maxce_node', 'oracle_node', 'fake_pr2')
RESPAWNED = NODES     # every node, killed mid-exploration, is restarted and the exploration completes


def _alive(pid: int) -> bool:
    """Whether `pid` runs (a zombie waiting to be reaped does not)."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except OSError:
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


def _nodes_of(run_dir: Path) -> dict[int, str]:
    """pid -> executable name of the live processes started with a world file from `run_dir`."""
    found = {}
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            args = (proc / 'cmdline').read_bytes().split(b'\0')
        except OSError:
            continue
        if any(str(run_dir).encode() in arg for arg in args) and _alive(int(proc.name)):
            names = [Path(arg.decode(errors='replace')).name for arg in args[:2]]
            node = next((n for n in names if n in NODES), None)
            if node is not None:          # not `jointdep explore` itself, whose arguments name the folder too
                found[int(proc.name)] = node
    return found


def _lines(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.exists() else 0


def _explore(processes, tmp_path: Path, *extra: str):
    run_dir, log, record = tmp_path / 'run', tmp_path / 'obs.jsonl', tmp_path / 'record.json'
    proc = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--actions', str(ACTIONS),
                            '--rate', str(RATE), '--candidates', '1000', '--run-dir', str(run_dir), '--log', str(log),
                            '--json', str(record), *extra], name='explore')
    return proc, run_dir, log, record


def _check_log_and_belief(log: Path, record: dict) -> None:
    """Every observation once, one query answer per step, and the final belief recomputed from the log."""
    logged = read_observation_log(log)
    assert logged.problems == ()
    identities = [observation_identity(o) for o in logged.observations]
    assert len(set(identities)) == len(identities), 'an observation was logged twice'
    assert sorted(o.joint for o in logged.observations if o.source == SWEEP) == ['drawer', 'key']
    steps = [o.step for o in logged.observations if o.source not in (SWEEP, *MOTION_SOURCES)]
    assert sorted(steps) == list(range(1, ACTIONS + 1)), steps
    assert record['final']['skipped_steps'] == []
    world = load_world('pr2_cabinet')
    segmentations = {joint: Segmentation(joint, b['lower'], b['upper'], b['bin_width'],
                                         np.array(b['border_probability']), 0)
                     for joint, b in record['borders'].items()}
    expected = Belief(world, segmentations=segmentations, use_changepoints=True)
    expected.extend(logged.observations)
    assert record['final']['observations'] == len(logged.observations)
    for joint, posterior in expected.posteriors().items():
        np.testing.assert_allclose([record['final']['belief'][joint][c] for c in posterior], list(posterior.values()),
                                   rtol=0, atol=1e-9, err_msg=joint)


@pytest.mark.parametrize('node', RESPAWNED)
def test_a_node_killed_mid_exploration_is_respawned_and_the_exploration_completes(
        node: str, processes, tmp_path: Path) -> None:
    proc, run_dir, log, record_path = _explore(processes, tmp_path, '--respawn')
    assert wait_until(lambda: _lines(log) >= KILL_AT or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    assert proc.poll() is None, processes.output(proc)
    victims = [pid for pid, name in _nodes_of(run_dir).items() if name == node]
    assert len(victims) == 1, _nodes_of(run_dir)
    environ = Path(f'/proc/{victims[0]}/environ').read_bytes().split(b'\0')
    assert f'{TRANSPORTS}={restartable(os.environ)[TRANSPORTS]}'.encode() in environ   # no shared memory to go deaf
    os.kill(victims[0], signal.SIGKILL)
    assert wait_until(lambda: proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    output = processes.output(proc)
    assert proc.returncode == 0, output
    assert f'respawn    {node} died (exit status -9)' in output
    record = json.loads(record_path.read_text())
    assert record['status'] == 'completed' and record['error'] is None
    assert [(r['node'], r['exit_status']) for r in record['restarts']] == [(node, -9)]
    assert record['restarts'][0]['observations'] >= KILL_AT - 2
    _check_log_and_belief(log, record)
    if node == 'cpd_node':
        restarted = (run_dir / 'cpd_node-1.log').read_text()
        assert 'restored from the motion journal' in restarted, restarted
    if node == 'fake_pr2':
        restarted = (run_dir / 'fake_pr2-1.log').read_text()
        assert 'fake_pr2_state.json' in restarted, restarted


def test_no_node_outlives_a_sigkilled_jointdep_explore(processes, tmp_path: Path) -> None:
    proc, run_dir, log, _record = _explore(processes, tmp_path, '--respawn')
    assert wait_until(lambda: _lines(log) >= 3 or proc.poll() is not None, RUN_LIMIT), processes.output(proc)
    nodes = _nodes_of(run_dir)
    assert sorted(nodes.values()) == sorted(NODES), nodes
    proc.send_signal(signal.SIGKILL)
    assert wait_until(lambda: proc.poll() is not None, 10.0)
    assert wait_until(lambda: not any(_alive(pid) for pid in nodes), 30.0), \
        {pid: name for pid, name in nodes.items() if _alive(pid)}


def test_a_respawning_graph_keeps_the_transports_the_environment_chose() -> None:
    assert restartable({})[TRANSPORTS] == 'UDPv4'
    assert restartable({TRANSPORTS: 'SHM'})[TRANSPORTS] == 'SHM'
