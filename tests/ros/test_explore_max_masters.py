"""`jointdep explore --max-masters 1` explores with the paper's one-master model: no pair in the belief."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from support import wait_until

ACTIONS = 2
RATE = 10            # simulated seconds per wall second, as the graph runner (GRAPH_RATE)


@pytest.mark.parametrize('max_masters', [1, 2])
def test_max_masters_reaches_the_belief(max_masters: int, processes, tmp_path: Path) -> None:
    out = tmp_path / 'record.json'
    proc = processes.start(['jointdep', 'explore', '--world', 'safe', '--actions', str(ACTIONS), '--rate', str(RATE),
                            '--candidates', '500', '--max-masters', str(max_masters), '--json', str(out),
                            '--run-dir', str(tmp_path / 'run')], name='explore')
    assert wait_until(lambda: proc.poll() is not None, 300.0), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    belief = json.loads(out.read_text())['final']['belief']
    pairs = sorted(c for posterior in belief.values() for c in posterior if '+' in c)
    assert bool(pairs) == (max_masters == 2), pairs
