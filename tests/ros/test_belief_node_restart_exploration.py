"""SIGKILL belief_node mid-exploration, restart it on its log: same belief again, exploration goes on, no duplicate."""

from __future__ import annotations

import signal

import numpy as np

from jointdep_core.belief import Belief
from jointdep_core.observations import MOTION_SOURCES, SWEEP, read_observation_log
from jointdep_core.world import load_world
from jointdep_msgs.msg import DependencyBelief
from jointdep_node.processes import find_executable
from jointdep_ros.conversions import belief_from_msg
from jointdep_node.qos import state_qos
from support import wait_until

ACTIONS = 8

def _exe(package: str, name: str) -> str:
    return str(find_executable(package, name))


def test_killed_belief_node_restarts_on_its_log_and_the_exploration_completes(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    beliefs: list[DependencyBelief] = []
    ros_probe.node.create_subscription(DependencyBelief, 'jointdep/belief', beliefs.append, state_qos())
    sim_time = ['-p', 'use_sim_time:=true']
    belief_args = [_exe('jointdep_ros', 'belief_node'), '--ros-args', '-p', f'log:={log}',
                   '-p', 'use_changepoints:=false', *sim_time]
    processes.start([_exe('jointdep_sim', 'fake_pr2'), '--ros-args', '-p', 'rate:=10.0'], name='fake_pr2')
    processes.start([_exe('jointdep_ros', 'oracle_node'), '--ros-args', *sim_time], name='oracle_node')
    first = processes.start(belief_args, name='belief_node')
    maxce = processes.start([_exe('jointdep_ros', 'maxce_node'), '--ros-args', '-p', f'max_actions:={ACTIONS}',
                             *sim_time], name='maxce_node')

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
