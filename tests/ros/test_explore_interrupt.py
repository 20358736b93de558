"""Ctrl-C during `jointdep explore` stops every node it started and exits with 130, quietly."""

from __future__ import annotations

import os
import signal
from pathlib import Path

from support import wait_until


def _children_of(run_dir: Path) -> list[int]:
    """Processes whose command line names the run folder (every node gets its world file from there)."""
    found = []
    for proc in Path('/proc').iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if str(run_dir).encode() in (proc / 'cmdline').read_bytes():
                found.append(int(proc.name))
        except OSError:
            continue
    return found


def test_ctrl_c_stops_the_whole_graph(processes, tmp_path: Path) -> None:
    run_dir = tmp_path / 'run'
    proc = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--actions', '30', '--no-cpd',
                            '--run-dir', str(run_dir)], name='explore')
    assert wait_until(lambda: 'step   1/30' in processes.output(proc), 90.0), processes.output(proc)
    assert len(_children_of(run_dir)) >= 4
    os.killpg(proc.pid, signal.SIGINT)  # the terminal's Ctrl-C: to explore's group (the nodes have their own)
    assert wait_until(lambda: proc.poll() is not None, 30.0)
    output = processes.output(proc)
    assert proc.returncode == 130, output
    assert 'Traceback' not in output and 'RuntimeError' not in output, output
    assert output.count('interrupted: stopping the nodes') == 1, output
    assert _children_of(run_dir) == []
    for name in ('fake_pr2', 'belief_node', 'maxce_node', 'oracle_node'):
        assert (run_dir / f'{name}.log').exists()
