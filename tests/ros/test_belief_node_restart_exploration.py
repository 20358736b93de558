"""Restarts mid-exploration: belief_node SIGKILLed and restarted on its log (same belief again, exploration goes on,
no duplicate); maxce_node started after a reset (goes on after the cleared steps, whose identities the ledger holds)."""

from __future__ import annotations

import signal

import numpy as np
import pytest
from std_srvs.srv import Trigger

from jointdep_core.belief import Belief
from jointdep_core.observations import MOTION_SOURCES, SWEEP, read_observation_log
from jointdep_core.world import load_world
from jointdep_msgs.msg import DependencyBelief
from jointdep_msgs.srv import GetBeliefState
from jointdep_node.names import BELIEF_LATEST, BELIEF_STATE, RESET
from jointdep_node.processes import find_executable
from jointdep_ros.conversions import belief_from_msg
from jointdep_node.qos import state_qos
from support import wait_until

ACTIONS = 8
TIMEOUT = 60.0
SIM_TIME = ['-p', 'use_sim_time:=true']

def _exe(package: str, name: str) -> str:
    return str(find_executable(package, name))


def _start_graph(processes, log) -> list[str]:
    """Start fake_pr2 and the oracle; belief_node's command line on `log` (without change points)."""
    processes.start([_exe('jointdep_sim', 'fake_pr2'), '--ros-args', '-p', 'rate:=10.0'], name='fake_pr2')
    processes.start([_exe('jointdep_ros', 'oracle_node'), '--ros-args', *SIM_TIME], name='oracle_node')
    return [_exe('jointdep_ros', 'belief_node'), '--ros-args', '-p', f'log:={log}', '-p', 'use_changepoints:=false',
            *SIM_TIME]


def _maxce_args() -> list[str]:
    return [_exe('jointdep_ros', 'maxce_node'), '--ros-args', '-p', f'max_actions:={ACTIONS}', *SIM_TIME]


@pytest.mark.restarts
def test_killed_belief_node_restarts_on_its_log_and_the_exploration_completes(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    beliefs: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, 'jointdep/belief', beliefs.append, state_qos())
    belief_args = _start_graph(processes, log)
    first = processes.start(belief_args, name='belief_node')
    maxce = processes.start(_maxce_args(), name='maxce_node')

    assert ros_probe.spin_until(lambda: any(b.observations >= 3 for b in beliefs), 120.0), processes.output(maxce)
    first.send_signal(signal.SIGKILL)
    assert wait_until(lambda: first.poll() is not None, 10.0)
    seen_before = {b.observations: belief_from_msg(b) for b in beliefs}
    logged = read_observation_log(log).observations
    beliefs.clear()

    processes.start(belief_args, name='belief_node_again')
    assert ros_probe.spin_until(lambda: bool(beliefs), 60.0)
    republished = beliefs[0]
    assert republished.observations == len(logged)
    expected = Belief(load_world('pr2_cabinet'), use_changepoints=False)
    expected.extend(logged)
    for joint, posterior in expected.posteriors().items():
        np.testing.assert_allclose([belief_from_msg(republished)[joint][c] for c in posterior],
                                   list(posterior.values()), rtol=0, atol=1e-12)
    if len(logged) in seen_before:
        assert belief_from_msg(republished) == seen_before[len(logged)]

    assert wait_until(lambda: maxce.poll() is not None, 300.0), processes.output(maxce)
    assert maxce.returncode == 0, processes.output(maxce)
    final = read_observation_log(log)
    assert final.problems == ()
    lines = log.read_text().splitlines()
    assert len(set(lines)) == len(lines), 'an observation was logged twice'
    assert [o.joint for o in final.observations if o.source == SWEEP] == ['drawer', 'key']
    queries = [o.step for o in final.observations if o.source not in (*MOTION_SOURCES, SWEEP)]
    assert queries == list(range(1, ACTIONS + 1))


@pytest.mark.restarts
def test_maxce_node_started_after_a_reset_continues_after_the_cleared_steps(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    beliefs: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, BELIEF_LATEST, beliefs.append, state_qos())
    processes.start(_start_graph(processes, log), name='belief_node')
    first = processes.start(_maxce_args(), name='maxce_node')
    assert ros_probe.spin_until(lambda: any(b.observations >= 4 for b in beliefs), 120.0), processes.output(first)
    first.send_signal(signal.SIGKILL)
    assert wait_until(lambda: first.poll() is not None, 10.0)

    reset = ros_probe.node.create_client(Trigger, RESET)
    assert reset.wait_for_service(timeout_sec=TIMEOUT)
    assert ros_probe.wait_future(reset.call_async(Trigger.Request()), TIMEOUT).success
    held = ros_probe.call(ros_probe.node.create_client(GetBeliefState, BELIEF_STATE), GetBeliefState.Request(),
                          TIMEOUT)
    archived = read_observation_log(tmp_path / 'obs.1.jsonl').observations
    assert held.epoch == 1 and not held.observations
    assert held.next_step == max(o.step for o in archived) + 1

    again = processes.start(_maxce_args(), name='maxce_node_again')
    assert wait_until(lambda: again.poll() is not None, 300.0), processes.output(again)
    assert again.returncode == 0, processes.output(again)
    steps = sorted({o.step for o in read_observation_log(log).observations})
    assert steps == list(range(held.next_step, ACTIONS + 1)), processes.output(again)
