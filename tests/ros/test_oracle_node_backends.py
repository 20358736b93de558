"""oracle_node: the human backend accepts only explicit answers on stdin; the sim backend forwards with a timeout."""

from __future__ import annotations

import subprocess

import pytest
from sensor_msgs.msg import JointState

from jointdep_msgs.srv import QueryLockingState
from jointdep_ros.cli.run import find_executable
from support import wait_until

ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))

SERVICE = '/jointdep/oracle/query'


def _query(ros_probe, client, joint: str):
    return client.call_async(QueryLockingState.Request(joint=joint))


def _start_human(processes):
    return processes.start([ORACLE, '--ros-args', '-p', 'backend:=human'], name='oracle_human',
                           stdin=subprocess.PIPE)


def _say(proc, text: str) -> None:
    proc.stdin.write(text.encode())
    proc.stdin.flush()


def test_human_oracle_reasks_on_garbage_and_accepts_u_and_l(processes, ros_probe) -> None:
    proc = _start_human(processes)
    states = ros_probe.node.create_publisher(JointState, '/joint_states', 10)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    # let the oracle see a configuration, so its answer carries it
    state = JointState(name=['drawer', 'key'], position=[0.1, 1.5])
    assert ros_probe.spin_until(lambda: states.get_subscription_count() > 0, 10.0)
    states.publish(state)
    ros_probe.spin_until(lambda: False, 0.5)

    future = _query(ros_probe, client, 'drawer')
    assert ros_probe.spin_until(lambda: "is joint 'drawer' locked?" in processes.output(proc), 10.0)
    assert 'drawer=0.1000, key=1.5000' in processes.output(proc)
    _say(proc, 'maybe\n')
    assert ros_probe.spin_until(lambda: 'please answer exactly' in processes.output(proc), 10.0)
    assert not future.done(), 'garbage must not answer the question'
    _say(proc, 'u\n')
    answer = ros_probe.wait_future(future, 10.0)
    assert answer.success and not answer.locked
    assert list(answer.names) == ['drawer', 'key']
    assert list(answer.positions) == pytest.approx([0.1, 1.5])

    future = _query(ros_probe, client, 'key')
    assert ros_probe.spin_until(lambda: "is joint 'key' locked?" in processes.output(proc), 10.0)
    _say(proc, ' LOCKED \n')
    answer = ros_probe.wait_future(future, 10.0)
    assert answer.success and answer.locked


def test_human_oracle_answers_failure_on_eof(processes, ros_probe) -> None:
    proc = _start_human(processes)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    future = _query(ros_probe, client, 'drawer')
    assert ros_probe.spin_until(lambda: "is joint 'drawer' locked?" in processes.output(proc), 10.0)
    _say(proc, 'yes\n')
    proc.stdin.close()
    answer = ros_probe.wait_future(future, 10.0)
    assert not answer.success
    assert 'EOF' in answer.message
    # the node keeps running and refuses to guess afterwards too
    answer = ros_probe.wait_future(_query(ros_probe, client, 'key'), 10.0)
    assert not answer.success and proc.poll() is None


def test_human_oracle_answers_failure_on_ctrl_c_and_exits_cleanly(processes, ros_probe) -> None:
    proc = _start_human(processes)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    future = _query(ros_probe, client, 'drawer')
    assert ros_probe.spin_until(lambda: "is joint 'drawer' locked?" in processes.output(proc), 10.0)
    proc.send_signal(2)  # SIGINT, what Ctrl-C at its terminal sends
    answer = ros_probe.wait_future(future, 10.0)
    assert not answer.success and 'interrupted' in answer.message
    assert wait_until(lambda: proc.poll() is not None, 10.0)
    assert proc.returncode == 0, processes.output(proc)


def test_sim_oracle_forwards_to_the_simulator_service(processes, ros_probe) -> None:
    calls: list[str] = []

    def truth(request, response):
        calls.append(request.joint)
        response.success, response.locked = True, request.joint == 'drawer'
        response.names, response.positions = ['drawer', 'key'], [0.0, 0.2]
        return response

    ros_probe.node.create_service(QueryLockingState, '/fake_pr2/locking_state', truth)
    proc = processes.start([ORACLE], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    answer = ros_probe.wait_future(_query(ros_probe, client, 'drawer'), 15.0)
    assert answer.success and answer.locked and list(answer.positions) == pytest.approx([0.0, 0.2])
    answer = ros_probe.wait_future(_query(ros_probe, client, 'key'), 15.0)
    assert answer.success and not answer.locked
    assert calls == ['drawer', 'key']


def test_sim_oracle_without_simulator_fails_after_its_timeout(processes, ros_probe) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'timeout:=0.5',
                            '-p', 'sim_service:=/nobody/here'], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    answer = ros_probe.wait_future(_query(ros_probe, client, 'drawer'), 10.0)
    assert not answer.success
    assert answer.message == '/nobody/here not available after 0.5 s'


def test_oracle_refuses_an_unknown_backend(processes) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'backend:=psychic'], name='oracle_bad')
    assert wait_until(lambda: proc.poll() is not None, 30.0)
    assert proc.returncode == 2
    assert "backend='psychic': must be one of sim, human" in processes.output(proc)


def test_jointdep_oracle_query_prints_the_answer_or_the_failure(processes, ros_probe) -> None:
    ros_probe.node.create_service(
        QueryLockingState, '/fake_pr2/locking_state',
        lambda req, res: QueryLockingState.Response(success=req.joint == 'drawer', locked=True,
                                                    message='' if req.joint == 'drawer' else 'unknown joint'))
    processes.start([ORACLE], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0)
    for joint, code, stream, text in (('drawer', 0, 'stdout', 'drawer: locked'),
                                      ('door', 1, 'stderr', 'door: no answer: unknown joint')):
        query = processes.start(['jointdep', 'oracle', 'query', joint], name=f'query_{joint}')
        assert ros_probe.spin_until(lambda: query.poll() is not None, 30.0)   # the probe serves meanwhile
        assert query.returncode == code
        assert processes.output(query).strip().splitlines()[-1] == text, stream
