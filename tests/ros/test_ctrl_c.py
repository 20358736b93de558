"""Ctrl-C at a terminal (SIGINT to the whole foreground process group) ends `jointdep run NODE` quietly.

The terminal delivers SIGINT to `jointdep run` and to the node it started at once, and `jointdep run`
also forwards what it gets, so the node sees two signals per Ctrl-C, four for a Ctrl-C pressed twice.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest

from support import wait_until

EXIT_WAIT = 30.0     # [s] at most, for everything to exit after the last SIGINT (only matters when it fails)
# (package, executable, parameters): every node the way `jointdep explore` runs it, minus the others
NODES = {
    'cpd_node': ('jointdep_ros', {'world': 'pr2_cabinet'}),
    'oracle_node': ('jointdep_ros', {'backend': 'sim'}),
    'belief_node': ('jointdep_ros', {'world': 'pr2_cabinet', 'log': '{tmp}/observations.jsonl'}),
    'fake_pr2': ('jointdep_sim', {'world': 'pr2_cabinet', 'state_file': '{tmp}/fake_pr2_state.json'}),
}


@pytest.mark.parametrize('presses', [1, 2])
@pytest.mark.parametrize('node', sorted(NODES))
def test_ctrl_c_to_the_process_group_ends_jointdep_run_and_its_node_quietly(node: str, presses: int, processes,
                                                                            ros_probe, ros_namespace: str,
                                                                            tmp_path: Path) -> None:
    package, parameters = NODES[node]
    args = ['jointdep', 'run', package, node, '--ros-args']
    for name, value in parameters.items():
        args += ['-p', f'{name}:={value.format(tmp=tmp_path)}']
    proc = processes.start(args, name=node)     # a session and process group of its own, as a terminal's job
    running = lambda: (node, ros_namespace) in ros_probe.node.get_node_names_and_namespaces()  # noqa: E731
    assert ros_probe.spin_until(running, 60.0), processes.output(proc)
    for _ in range(presses):
        os.killpg(proc.pid, signal.SIGINT)
    if not wait_until(lambda: proc.poll() is not None, EXIT_WAIT):
        os.killpg(proc.pid, signal.SIGABRT)      # faulthandler (PYTHONFAULTHANDLER) writes every thread's stack
        wait_until(lambda: proc.poll() is not None, EXIT_WAIT)
        raise AssertionError(f'still running {EXIT_WAIT:g} s after SIGINT:\n{processes.output(proc)}')
    output = processes.output(proc)
    assert proc.returncode in (0, 130), output
    assert 'Traceback' not in output and 'KeyboardInterrupt' not in output, output
    # the node itself has left the graph: `jointdep run` did not end before its child
    assert ros_probe.spin_until(lambda: not running(), 10.0), output
