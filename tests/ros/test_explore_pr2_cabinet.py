"""`jointdep explore` on the paper's cabinet: MaxCE learns "drawer depends on key" in 8 actions, random less so."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from support import wait_until

RANDOM_SEEDS = (0, 1, 2)
_MAXCE_RUN: dict[str, dict] = {}   # the MaxCE record of the first test, reused by the comparison


def _explore(processes, tmp_path: Path, strategy: str, seed: int, *extra: str) -> dict:
    out = tmp_path / f'{strategy}{seed}.json'
    proc = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--strategy', strategy,
                            '--actions', '8', '--seed', str(seed), '--json', str(out),
                            '--rate', '10', '--run-dir', str(tmp_path / f'{strategy}{seed}{len(extra)}'), *extra],
                           name=f'explore_{strategy}{seed}')
    assert wait_until(lambda: proc.poll() is not None, 240.0), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    return json.loads(out.read_text())


def test_maxce_learns_that_the_drawer_depends_on_the_key(processes, tmp_path: Path) -> None:
    plot = tmp_path / 'fig6.png'
    record = _explore(processes, tmp_path, 'maxce', 0, '--plot', str(plot))
    final = record['final']['belief']
    assert final['drawer']['key'] >= 0.9
    assert max(final['key'], key=final['key'].get) == 'independent'
    assert record['truth'] == {'drawer': 'key', 'key': 'independent'}
    assert [s['step'] for s in record['steps']] == list(range(1, 9))
    assert record['final']['correct'] == 2 and record['final']['skipped_steps'] == []
    # every step's record is consistent: belief sums to one, the reached configuration is a full one
    for step in record['steps']:
        assert set(step['reached']) == {'drawer', 'key'}
        for posterior in step['belief'].values():
            assert sum(posterior.values()) == pytest.approx(1.0)
    output = processes.output(processes.procs[-1][0])
    assert 'drawer  key' in output and 'correctly classified: 2 of 2' in output
    assert plot.stat().st_size > 10000
    # the log holds exactly the observations of the run
    lines = Path(record['final']['log']).read_text().splitlines()
    assert len(set(lines)) == len(lines) == record['final']['observations']
    sweep = [json.loads(line) for line in lines if json.loads(line)['source'] == 'sweep']
    assert [(o['joint'], o['locked']) for o in sweep] == [('drawer', True), ('key', False)]
    queries = [json.loads(line) for line in lines
               if json.loads(line)['source'] not in ('failed_motion', 'reached_motion', 'sweep')]
    assert [o['step'] for o in queries] == list(range(1, 9))
    assert {o['exploration'] for o in map(json.loads, lines)} == {record['exploration']}
    # the learned borders are in the record: the key's feedback band [1.27, 1.62] is found at both ends
    borders = record['borders']['key']
    for end in (1.27, 1.62):
        near = int((end - borders['lower']) / borders['bin_width'])
        assert max(borders['border_probability'][near - 2:near + 3]) > 0.5
    assert [o['locked'] for o in queries] == [s['locked'] for s in record['steps']]
    failed = {json.loads(line)['step'] for line in lines if json.loads(line)['source'] == 'failed_motion'}
    assert failed == {s['step'] for s in record['steps'] if s['failed_motion']}
    _MAXCE_RUN['seed0'] = record


def test_random_choices_end_less_certain_than_maxce(processes, tmp_path: Path) -> None:
    maxce = _MAXCE_RUN.get('seed0') or _explore(processes, tmp_path, 'maxce', 0)
    randoms = [_explore(processes, tmp_path, 'random', seed) for seed in RANDOM_SEEDS]
    p_random = sum(r['final']['belief']['drawer']['key'] for r in randoms) / len(randoms)
    h_random = sum(r['final']['entropy_sum'] for r in randoms) / len(randoms)
    assert p_random < maxce['final']['belief']['drawer']['key']
    assert h_random > maxce['final']['entropy_sum']
    assert all(r['strategy'] == 'random' for r in randoms)
