"""Services answer every one of many concurrent requests (ROS's default queue of 10 dropped the rest)."""

from __future__ import annotations

from std_srvs.srv import Trigger

from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from jointdep_node.qos import service_qos

BELIEF_NODE = str(find_executable('jointdep_ros', 'belief_node'))
FAKE_PR2 = str(find_executable('jointdep_sim', 'fake_pr2'))
ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))
TIMEOUT = 30.0        # [s] bound of each wait for a server
ANSWERS = 120.0       # [s] bound of the wait for all concurrent answers on a loaded machine


def test_belief_node_answers_twenty_concurrent_resets(processes, ros_probe, tmp_path) -> None:
    log = tmp_path / 'obs.jsonl'
    proc = processes.start([BELIEF_NODE, '--ros-args', '-p', f'log:={log}', '-p', 'use_changepoints:=false'],
                           name='belief_node')
    client = ros_probe.node.create_client(Trigger, 'jointdep/reset', qos_profile=service_qos())
    assert client.wait_for_service(timeout_sec=TIMEOUT), processes.output(proc)
    first = ros_probe.call(client, Trigger.Request(), TIMEOUT)      # answers reach this client from here on
    assert first.success, first.message
    futures = [client.call_async(Trigger.Request()) for _ in range(20)]
    assert ros_probe.spin_until(lambda: all(f.done() for f in futures), ANSWERS), \
        f'{sum(f.done() for f in futures)} of {len(futures)} resets answered'
    assert all(f.result().success for f in futures), [f.result().message for f in futures]
    epochs = sorted(int(f.result().message.split('(epoch ')[1].split(')')[0]) for f in futures)
    assert epochs[-1] - epochs[0] == len(futures) - 1 and len(set(epochs)) == len(futures)


def test_the_sim_oracle_answers_two_hundred_concurrent_queries_with_the_truth(processes, ros_probe) -> None:
    sim = processes.start([FAKE_PR2, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'rate:=4.0'], name='fake_pr2')
    oracle = processes.start([ORACLE, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'timeout:=60.0'],
                             name='oracle_node')
    client = ros_probe.node.create_client(QueryLockingState, 'jointdep/oracle/query', qos_profile=service_qos())
    assert client.wait_for_service(timeout_sec=TIMEOUT), processes.output(sim) + processes.output(oracle)
    ros_probe.responses_reach(client, TIMEOUT)
    first = ros_probe.call(client, QueryLockingState.Request(joint='drawer'), TIMEOUT)
    assert first.success, first.message + processes.output(oracle)
    joints = ['drawer', 'key'] * 100
    futures = [client.call_async(QueryLockingState.Request(joint=joint)) for joint in joints]
    assert ros_probe.spin_until(lambda: all(f.done() for f in futures), ANSWERS), \
        f'{sum(f.done() for f in futures)} of {len(futures)} queries answered'
    answers = [f.result() for f in futures]
    assert all(a.success for a in answers), sorted({a.message for a in answers if not a.success})
    # at the start the key is at 0: the drawer is locked, the key free
    assert [a.locked for a in answers] == [joint == 'drawer' for joint in joints]
