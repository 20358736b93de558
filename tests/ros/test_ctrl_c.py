"""Ctrl-C at a terminal (SIGINT to the whole foreground process group) ends `jointdep run NODE` and the
verbs that spin a node of their own quietly.

The terminal delivers SIGINT to `jointdep run` and to the node it started at once, and `jointdep run`
also forwards what it gets, so the node sees two signals per Ctrl-C, four for a Ctrl-C pressed twice.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from jointdep_msgs.msg import DependencyBelief, JointDependency
from jointdep_node import interrupts
from jointdep_node.context import PrivateNode
from jointdep_node.names import BELIEF_LATEST
from jointdep_node.qos import state_qos
from support import wait_until

EXIT_WAIT = 30.0     # [s] at most, for everything to exit after the last SIGINT (only matters when it fails)
TAKE_TRIES = 8       # Ctrl-C presses, each to a new `jointdep belief --watch`, while it takes large beliefs
LARGE_BELIEF = 100   # joints of the belief it takes: building the Python message is most of its time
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
    # `jointdep run` did not end before its child: no process of the group is left (the graph is no
    # witness here: a dead node whose farewell DDS message was lost stays in it until its lease ends)
    assert wait_until(lambda: not _group_alive(proc.pid), EXIT_WAIT), output


def _group_alive(pgid: int) -> bool:
    """Whether a process of the process group `pgid` still exists."""
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _large_belief(joints: int) -> DependencyBelief:
    """A belief over `joints` joints, each with every other joint as a candidate master."""
    names = [f'joint{i}' for i in range(joints)]
    return DependencyBelief(observations=1, revision=1, exploration='xctrlc', entropy_sum=1.0, joints=[
        JointDependency(joint=joint, candidates=[*(n for n in names if n != joint), 'independent'],
                        probability=[1.0 / joints] * joints, entropy=1.0) for joint in names])


def _publishing_until(publisher: Any, message: Any, done: Callable[[], bool], timeout: float) -> bool:
    """Publish `message` again and again until `done()` holds (True) or `timeout` seconds have passed (False)."""
    return wait_until(lambda: done() or publisher.publish(message), timeout, interval=0.0)


def test_ctrl_c_while_a_verb_takes_messages_ends_it_quietly(processes, ros_probe, tmp_path: Path) -> None:
    """Ctrl-C lands while rclpy builds a taken message (Python code run from C++) in most of these presses:
    it must still end the verb with 0 or 130 and no traceback, never a RuntimeError out of pybind11."""
    publisher = ros_probe.node.create_publisher(DependencyBelief, BELIEF_LATEST, state_qos())
    belief = _large_belief(LARGE_BELIEF)
    publisher.publish(belief)
    for press in range(TAKE_TRIES):
        proc = processes.start(['jointdep', 'belief', '--watch', '--timeout', '30'], name=f'belief-{press}')
        shown = lambda: 'belief after 1 observations' in processes.output(proc) or proc.poll() is not None  # noqa: E731
        assert _publishing_until(publisher, belief, shown, 60.0), processes.output(proc)
        publisher.publish(belief)             # one more on its way while the signal arrives
        os.killpg(proc.pid, signal.SIGINT)
        # keep it taking beliefs until it has ended
        assert _publishing_until(publisher, belief, lambda: proc.poll() is not None, EXIT_WAIT), \
            f'still running {EXIT_WAIT:g} s after SIGINT'
        output = processes.output(proc)
        assert proc.returncode in (0, 130), f'press {press + 1}: exit status {proc.returncode}\n{output}'
        assert 'Traceback' not in output and 'RuntimeError' not in output, f'press {press + 1}:\n{output}'


def test_a_ctrl_c_while_a_commands_node_lives_waits_for_its_next_spin() -> None:
    """A Ctrl-C just before the command creates a subscription (rclpy's Python code, two lists updated in
    turn) is raised by the next spin, not inside the creation: the node is then destroyed without error."""
    previous = signal.getsignal(signal.SIGINT)
    interrupts.install()            # what `jointdep VERB` does first
    try:
        with PrivateNode('ctrl_c_probe') as probe:
            try:
                signal.raise_signal(signal.SIGINT)      # handled at the next bytecode, before the creation below
                subscription = probe.node.create_subscription(DependencyBelief, BELIEF_LATEST, lambda _: None,
                                                              state_qos())
            except KeyboardInterrupt:
                pytest.fail('the Ctrl-C was raised before the node spun')
            assert subscription in probe.node.subscriptions
            with pytest.raises(KeyboardInterrupt):
                probe.spin(0.0)
        with pytest.raises(KeyboardInterrupt):      # with no node of the command left, at once
            signal.raise_signal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, previous)
