"""Ctrl-C stops a node run by spin_node whatever its callbacks do, and never cuts one off halfway."""

from __future__ import annotations

import signal
import sys
from pathlib import Path


from support import wait_until
from waits import wait_for_log

NODE = Path(__file__).with_name('callback_node.py')
EXIT_WAIT = 30.0     # [s] at most, for the node to exit after SIGINT (the endless callback never returns)


def _interrupted(processes, mode: str) -> str:
    """Start callback_node, SIGINT it once its callback runs, and return its output once it exited 0."""
    proc = processes.start([sys.executable, str(NODE), mode], name='callback_node')
    wait_for_log(lambda: processes.output(proc), 'callback started')
    proc.send_signal(signal.SIGINT)
    assert wait_until(lambda: proc.poll() is not None, EXIT_WAIT), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    return processes.output(proc)


def test_ctrl_c_lets_a_running_callback_finish(processes) -> None:
    assert 'callback finished' in _interrupted(processes, 'finish')


def test_ctrl_c_stops_a_node_whose_callback_never_returns(processes) -> None:
    _interrupted(processes, 'hang')
