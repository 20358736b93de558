"""oracle_node: human backend (explicit answers only, needs a configuration), sim backend (forwarded, never starved)."""

from __future__ import annotations

import math
import subprocess

import pytest
from rcl_interfaces.srv import GetParameters
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.parameter import parameter_value_to_python
from rclpy.task import Future
from sensor_msgs.msg import JointState

from jointdep_msgs.srv import QueryLockingState
from jointdep_node.qos import service_qos
from jointdep_node.processes import find_executable
from support import wait_until
from waits import publish_until, publish_until_ready, wait_for_log

ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))

SERVICE = 'jointdep/oracle/query'
CONFIGURATION = JointState(name=['drawer', 'key'], position=[0.1, 1.5])


def _query(client, joint: str):
    return client.call_async(QueryLockingState.Request(joint=joint))


def _start_human(processes, *params: str):
    args = [ORACLE, '--ros-args', '-p', 'backend:=human']
    for param in params:
        args += ['-p', param]
    return processes.start(args, name='oracle_human', stdin=subprocess.PIPE)


def _say(proc, text: str) -> None:
    proc.stdin.write(text.encode())
    proc.stdin.flush()


def _human_with_configuration(processes, ros_probe, *params: str, state: JointState = CONFIGURATION):
    """A human oracle that has reported the configuration `state`, and a client of it."""
    proc = _start_human(processes, *params)
    states = ros_probe.node.create_publisher(JointState, 'joint_states', 10)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    publish_until_ready(ros_probe, lambda: states.publish(state), 'oracle_node')
    return proc, states, client


def _asked(processes, proc, ros_probe, joint: str, after: int = 0) -> int:
    """Wait until the oracle asks about `joint`; returns where the question ends in its output."""
    return wait_for_log(lambda: processes.output(proc), f"is joint '(?:{joint})' locked\\?.*\n.*\\(u\\):",
                        spin=ros_probe.spin_until, after=after).end()


def test_human_oracle_reasks_on_garbage_and_accepts_u_and_l(processes, ros_probe) -> None:
    proc, _, client = _human_with_configuration(processes, ros_probe)
    future = _query(client, 'drawer')
    end = _asked(processes, proc, ros_probe, 'drawer')
    assert 'drawer=0.1000, key=1.5000' in processes.output(proc)
    _say(proc, 'maybe\n')
    wait_for_log(lambda: processes.output(proc), 'please answer exactly', spin=ros_probe.spin_until, after=end)
    assert not future.done(), 'garbage must not answer the question'
    _say(proc, 'u\n')
    answer = ros_probe.wait_future(future, 10.0)
    assert answer.success and not answer.locked
    assert answer.p_wrong == 0.02            # a person may mistype: the default human_p_wrong
    assert list(answer.names) == ['drawer', 'key']
    assert list(answer.positions) == pytest.approx([0.1, 1.5])

    future = _query(client, 'key')
    _asked(processes, proc, ros_probe, 'key')
    _say(proc, ' LOCKED \n')
    answer = ros_probe.wait_future(future, 10.0)
    assert answer.success and answer.locked


def test_human_oracle_without_a_configuration_says_so_instead_of_asking(processes, ros_probe) -> None:
    proc = _start_human(processes)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    answer = ros_probe.wait_future(_query(client, 'drawer'), 10.0)
    assert not answer.success and answer.message.startswith('no joint states yet')
    assert "is joint 'drawer' locked?" not in processes.output(proc)
    # the observable state to retry on: once the oracle has a configuration, it asks
    states = ros_probe.node.create_publisher(JointState, 'joint_states', 10)
    publish_until_ready(ros_probe, lambda: states.publish(CONFIGURATION), 'oracle_node')
    future = _query(client, 'drawer')
    _asked(processes, proc, ros_probe, 'drawer')
    _say(proc, 'l\n')
    assert ros_probe.wait_future(future, 10.0).locked


def test_human_oracle_refuses_joints_it_has_no_position_of(processes, ros_probe) -> None:
    proc, _, client = _human_with_configuration(processes, ros_probe)
    for joint, text in (('door', "joint 'door' is not a joint of this world (known: drawer, key)"),
                        ('', "joint '' is not a joint name"), ('a b ', "joint 'a b ' is not a joint name")):
        answer = ros_probe.wait_future(_query(client, joint), 10.0)
        assert not answer.success and answer.message == text
    assert 'locked?' not in processes.output(proc)


def test_human_oracle_rejects_bad_joint_states_and_keeps_the_last_good_one(processes, ros_probe) -> None:
    proc, states, client = _human_with_configuration(processes, ros_probe, 'world:=pr2_cabinet',
                                                      'warn_period:=0.01')
    bad = JointState(name=['drawer', 'key'], position=[0.2, math.nan])
    publish_until(ros_probe, lambda: states.publish(bad), lambda: '/joint_states: rejected: ' in processes.output(proc))
    far = JointState(name=['drawer', 'key'], position=[5.0, 1.0])
    publish_until(ros_probe, lambda: states.publish(far), lambda: 'outside its limits' in processes.output(proc))
    output = processes.output(proc)
    assert 'position[1] (key) is nan, not a finite number' in output
    assert 'position[0] (drawer) is 5, outside its limits [0, 0.35]' in output
    future = _query(client, 'key')
    _asked(processes, proc, ros_probe, 'key')
    _say(proc, 'u\n')
    answer = ros_probe.wait_future(future, 10.0)
    assert answer.success and list(answer.positions) == pytest.approx([0.1, 1.5])


def test_human_oracle_asks_concurrent_questions_one_after_the_other(processes, ros_probe) -> None:
    proc, _, client = _human_with_configuration(processes, ros_probe)
    first, second = _query(client, 'drawer'), _query(client, 'key')
    end = _asked(processes, proc, ros_probe, 'drawer|key')
    asked_first = 'drawer' if "'drawer' locked?" in processes.output(proc)[:end] else 'key'
    _say(proc, 'l\n')
    _asked(processes, proc, ros_probe, 'key' if asked_first == 'drawer' else 'drawer', after=end)
    _say(proc, 'u\n')
    answers = {'drawer': ros_probe.wait_future(first, 10.0), 'key': ros_probe.wait_future(second, 10.0)}
    assert answers[asked_first].locked and answers[asked_first].success
    other = 'key' if asked_first == 'drawer' else 'drawer'
    assert answers[other].success and not answers[other].locked


def test_human_oracle_answers_failure_on_eof_and_stops(processes, ros_probe) -> None:
    proc, _, client = _human_with_configuration(processes, ros_probe)
    future = _query(client, 'drawer')
    _asked(processes, proc, ros_probe, 'drawer')
    _say(proc, 'yes\n')
    proc.stdin.close()
    answer = ros_probe.wait_future(future, 10.0)
    assert not answer.success
    assert answer.message == 'the input ended (EOF)'
    # nobody is left to answer: the oracle stops instead of refusing every later question
    assert wait_until(lambda: proc.poll() is not None, 30.0), processes.output(proc)
    assert proc.returncode == 1, processes.output(proc)


def test_human_oracle_answers_failure_on_ctrl_c_and_exits_cleanly(processes, ros_probe) -> None:
    proc, _, client = _human_with_configuration(processes, ros_probe)
    future = _query(client, 'drawer')
    _asked(processes, proc, ros_probe, 'drawer')
    proc.send_signal(2)  # SIGINT, what Ctrl-C at its terminal sends
    answer = ros_probe.wait_future(future, 10.0)
    assert not answer.success and 'interrupted' in answer.message
    assert wait_until(lambda: proc.poll() is not None, 10.0)
    assert proc.returncode == 0, processes.output(proc)


def _truth(calls: list[str]):
    def truth(request, response):
        calls.append(request.joint)
        response.success, response.locked = True, request.joint == 'drawer'
        response.names, response.positions = ['drawer', 'key'], [0.0, 0.2]
        return response
    return truth


def test_sim_oracle_forwards_to_the_simulator_service(processes, ros_probe) -> None:
    calls: list[str] = []
    ros_probe.node.create_service(QueryLockingState, 'fake_pr2/locking_state', _truth(calls))
    proc = processes.start([ORACLE], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    answer = ros_probe.wait_future(_query(client, 'drawer'), 15.0)
    assert answer.success and answer.locked and list(answer.positions) == pytest.approx([0.0, 0.2])
    assert answer.p_wrong == 0.0             # the simulator's ground truth is certain
    answer = ros_probe.wait_future(_query(client, 'key'), 15.0)
    assert answer.success and not answer.locked
    assert calls == ['drawer', 'key']


def test_sim_oracle_answers_twenty_concurrent_queries(processes, ros_probe) -> None:
    """The simulator answers only once all 20 requests reached it: a thread-per-request oracle cannot pass."""
    count = 20
    arrived: list[str] = []
    all_there = Future()

    async def truth(request, response):
        arrived.append(request.joint)
        if len(arrived) == count:
            all_there.set_result(True)
        await all_there
        response.success, response.locked = True, request.joint.endswith('odd')
        response.names, response.positions = ['drawer', 'key'], [0.0, 0.2]
        return response

    ros_probe.node.create_service(QueryLockingState, 'fake_pr2/locking_state', truth, qos_profile=service_qos(),
                                  callback_group=ReentrantCallbackGroup())
    proc = processes.start([ORACLE, '--ros-args', '-p', 'timeout:=60.0'], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE, qos_profile=service_qos())
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    joints = [f'joint{i}_{"odd" if i % 2 else "even"}' for i in range(count)]
    futures = [_query(client, joint) for joint in joints]
    assert ros_probe.spin_until(lambda: all(f.done() for f in futures), 60.0), \
        f'{len(arrived)} of {count} requests reached the simulator'
    answers = [f.result() for f in futures]
    assert all(a.success for a in answers), [a.message for a in answers if not a.success]
    assert [a.locked for a in answers] == [j.endswith('odd') for j in joints]
    assert sorted(arrived) == sorted(joints)


def test_sim_oracle_refuses_empty_malformed_and_unknown_joints_without_asking(processes, ros_probe) -> None:
    calls: list[str] = []
    ros_probe.node.create_service(QueryLockingState, 'fake_pr2/locking_state', _truth(calls))
    proc = processes.start([ORACLE, '--ros-args', '-p', 'world:=pr2_cabinet'], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    for joint, text in (('', "joint '' is not a joint name"),
                        ('lid', "joint 'lid' is not a joint of this world (known: drawer, key)"),
                        ('drawer\n', "joint 'drawer\\n' is not a joint name"),
                        ('x' * 1000, "joint 'xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx...' is not a joint name")):
        answer = ros_probe.wait_future(_query(client, joint), 15.0)
        assert not answer.success and answer.message == text
    assert ros_probe.wait_future(_query(client, 'key'), 15.0).success
    assert calls == ['key']


def test_sim_oracle_without_simulator_fails_after_its_timeout(processes, ros_probe) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'timeout:=0.5',
                            '-p', 'sim_service:=/nobody/here'], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    answer = ros_probe.wait_future(_query(client, 'drawer'), 10.0)
    assert not answer.success
    assert answer.message == '/nobody/here not available after 0.5 s'


def test_sim_oracle_whose_simulator_never_answers_fails_after_its_timeout(processes, ros_probe, ros_namespace) -> None:
    never = Future()

    async def silent(request, response):
        await never
        return response

    ros_probe.node.create_service(QueryLockingState, 'fake_pr2/locking_state', silent,
                                  callback_group=ReentrantCallbackGroup())
    proc = processes.start([ORACLE, '--ros-args', '-p', 'timeout:=1.0'], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    answers = [ros_probe.wait_future(f, 30.0) for f in [_query(client, 'drawer'), _query(client, 'key')]]
    assert [a.message for a in answers] == [f'{ros_namespace}/fake_pr2/locking_state did not answer within 1 s'] * 2
    never.set_result(True)


def test_oracle_names_are_relative_so_a_namespace_moves_it(processes, ros_probe, ros_namespace) -> None:
    calls: list[str] = []
    cabinet = f'{ros_namespace}/cabinet1'
    ros_probe.node.create_service(QueryLockingState, 'cabinet1/fake_pr2/locking_state', _truth(calls))
    proc = processes.start([ORACLE, '--ros-args', '-r', f'__ns:={cabinet}'], name='oracle_ns')
    client = ros_probe.node.create_client(QueryLockingState, 'cabinet1/jointdep/oracle/query')
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    ros_probe.responses_reach(client, 30.0)
    assert ros_probe.wait_future(_query(client, 'drawer'), 15.0).locked
    assert calls == ['drawer']
    assert f'serving {cabinet}/jointdep/oracle/query' in processes.output(proc)
    assert f'forwarding to {cabinet}/fake_pr2/locking_state' in processes.output(proc)
    query = processes.start(['jointdep', 'oracle', 'query', 'key', '--namespace', cabinet], name='query_ns')
    assert ros_probe.spin_until(lambda: query.poll() is not None, 30.0)
    assert query.returncode == 0 and processes.output(query).strip().splitlines()[-1] == 'key: unlocked'


def test_oracle_refuses_an_unknown_backend(processes) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'backend:=psychic'], name='oracle_bad')
    assert wait_until(lambda: proc.poll() is not None, 30.0)
    assert proc.returncode == 2
    assert "backend='psychic': must be one of sim, human" in processes.output(proc)


def test_oracle_refuses_an_unknown_world(processes) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'world:=atlantis'], name='oracle_bad_world')
    assert wait_until(lambda: proc.poll() is not None, 30.0)
    assert proc.returncode == 2
    assert 'cannot start' in processes.output(proc) and 'atlantis' in processes.output(proc)


def test_jointdep_oracle_query_prints_the_answer_or_the_failure(processes, ros_probe) -> None:
    ros_probe.node.create_service(
        QueryLockingState, 'fake_pr2/locking_state',
        lambda req, res: QueryLockingState.Response(success=req.joint == 'drawer', locked=True,
                                                    message='' if req.joint == 'drawer' else 'unknown joint'))
    processes.start([ORACLE], name='oracle_sim')
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0)
    ros_probe.responses_reach(client, 30.0)
    for joint, code, stream, text in (('drawer', 0, 'stdout', 'drawer: locked'),
                                      ('door', 1, 'stderr', 'door: no answer: unknown joint')):
        query = processes.start(['jointdep', 'oracle', 'query', joint], name=f'query_{joint}')
        assert ros_probe.spin_until(lambda: query.poll() is not None, 30.0)   # the probe serves meanwhile
        assert query.returncode == code
        assert processes.output(query).strip().splitlines()[-1] == text, stream


def test_jointdep_oracle_serve_passes_its_options_and_the_ros_arguments_to_the_node(
        processes, ros_probe, ros_namespace) -> None:
    proc = processes.start(['jointdep', 'oracle', 'serve', '--backend', 'probe', '--world', 'pr2_cabinet',
                            '--ros-args', '-r', f'__ns:={ros_namespace}/served', '-p', 'timeout:=0.5'],
                           name='oracle_serve')
    client = ros_probe.node.create_client(GetParameters, 'served/oracle_node/get_parameters')
    assert client.wait_for_service(timeout_sec=30.0), processes.output(proc)
    names = ['backend', 'world', 'timeout']
    answer = ros_probe.call(client, GetParameters.Request(names=names), 30.0)
    assert [parameter_value_to_python(v) for v in answer.values] == ['probe', 'pr2_cabinet', 0.5]
    query = ros_probe.node.create_client(QueryLockingState, 'served/' + SERVICE)
    assert query.wait_for_service(timeout_sec=30.0)
