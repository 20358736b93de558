"""`jointdep explore` on seeded random environments of three Tab. II objects: MaxCE with change points, 30 actions."""

from __future__ import annotations

import json
import math
from pathlib import Path

from support import wait_until

SEEDS = (1, 2)       # two seeds only: each run takes about half a minute on two cores
ACTIONS = 30
RATE = 10            # simulated seconds per wall second, as the graph runner (GRAPH_RATE)


def test_maxce_with_change_points_classifies_most_joints_of_random_environments(processes, tmp_path: Path) -> None:
    correct = {}
    for seed in SEEDS:
        out = tmp_path / f'random_{seed}.json'
        proc = processes.start(['jointdep', 'explore', '--world', f'random_{seed}', '--actions', str(ACTIONS),
                                '--seed', str(seed), '--rate', str(RATE), '--json', str(out),
                                '--run-dir', str(tmp_path / f'run{seed}')],
                               name=f'explore_random_{seed}')
        assert wait_until(lambda: proc.poll() is not None, 400.0), processes.output(proc)
        assert proc.returncode == 0, processes.output(proc)
        record = json.loads(out.read_text())
        assert record['final']['joints'] == 6 and len(record['steps']) == ACTIONS
        correct[seed] = record['final']['correct']
    print(f'correctly classified of 6, by seed: {correct}')
    assert sum(count >= 5 for count in correct.values()) > len(SEEDS) / 2, correct
    assert math.isfinite(record['final']['entropy_sum'])
