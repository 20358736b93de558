"""oracle_node backend probe against fake_pr2: answers by touch agree with the truth, the furniture stays put."""

from __future__ import annotations

import json
from pathlib import Path

from ament_index_python.packages import get_package_prefix
from sensor_msgs.msg import JointState

from jointdep_core.probe import ProbeSettings
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from jointdep_node.readiness import wait_ready
from support import wait_until
from waits import publish_until_ready

ORACLE = str(find_executable('jointdep_ros', 'oracle_node'))
FAKE_PR2 = str(Path(get_package_prefix('jointdep_sim')) / 'lib' / 'jointdep_sim' / 'fake_pr2')
SERVICE = 'jointdep/oracle/query'


def _start(processes, state_file: Path, *oracle_params: str):
    """fake_pr2 on pr2_cabinet from `state_file` at 2 x real time, and a probe oracle on its clock."""
    sim = processes.start([FAKE_PR2, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'rate:=2.0',
                           '-p', f'state_file:={state_file}'], name='fake_pr2')
    args = [ORACLE, '--ros-args', '-p', 'backend:=probe', '-p', 'world:=pr2_cabinet', '-p', 'use_sim_time:=true']
    for param in oracle_params:
        args += ['-p', param]
    return sim, processes.start(args, name='oracle_probe')


def _ask(ros_probe, client, joint: str):
    return ros_probe.wait_future(client.call_async(QueryLockingState.Request(joint=joint)), 60.0)


def test_probe_oracle_agrees_with_the_truth_and_puts_the_furniture_back(processes, ros_probe, tmp_path) -> None:
    state_file = tmp_path / 'state.json'
    state_file.write_text('{"drawer": 0.12, "key": 1.45}', encoding='utf-8')   # key in its window: drawer free
    _, oracle = _start(processes, state_file)
    states: list[JointState] = []
    ros_probe.node.create_subscription(JointState, 'joint_states', states.append, 100)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    truth = ros_probe.node.create_client(QueryLockingState, 'fake_pr2/locking_state')
    assert client.wait_for_service(timeout_sec=30.0) and truth.wait_for_service(timeout_sec=30.0), \
        processes.output(oracle)
    ros_probe.responses_reach(client, 30.0)
    ros_probe.responses_reach(truth, 30.0)
    wait_ready(ros_probe, ['oracle_node'], 30.0)
    assert ros_probe.spin_until(lambda: bool(states), 30.0)
    for joint in ('drawer', 'key'):
        answer = _ask(ros_probe, client, joint)
        assert answer.success, answer.message
        assert answer.locked == _ask(ros_probe, truth, joint).locked
        assert 0.0 < answer.p_wrong <= ProbeSettings().p_wrong_floor
        assert list(answer.names) == ['drawer', 'key']
        drawer, key = answer.positions
        assert abs(drawer - 0.12) <= 1e-3 and abs(key - 1.45) <= 0.0087     # the controller's tolerances
    assert 'probe of drawer: unlocked' in processes.output(oracle)
    # the fake robot's own record of where the furniture is, saved after every motion
    config = json.loads(state_file.read_text(encoding='utf-8'))
    assert abs(config['drawer'] - 0.12) <= 1e-3 and abs(config['key'] - 1.45) <= 0.0087


def test_probe_oracle_finds_the_drawer_locked_at_the_start(processes, ros_probe, tmp_path) -> None:
    _, oracle = _start(processes, tmp_path / 'state.json')       # no file: every joint at its lower limit
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(oracle)
    ros_probe.responses_reach(client, 30.0)
    wait_ready(ros_probe, ['oracle_node'], 30.0)
    answer = _ask(ros_probe, client, 'drawer')
    assert answer.success and answer.locked, answer.message
    answer = _ask(ros_probe, client, 'key')
    assert answer.success and not answer.locked, answer.message


def test_probe_oracle_without_a_motion_server_answers_failure_with_the_reason(processes, ros_probe) -> None:
    oracle = processes.start([ORACLE, '--ros-args', '-p', 'backend:=probe', '-p', 'world:=pr2_cabinet',
                              '-p', 'move_action:=/nobody/moves', '-p', 'timeout:=0.5'], name='oracle_probe')
    states = ros_probe.node.create_publisher(JointState, 'joint_states', 10)
    client = ros_probe.node.create_client(QueryLockingState, SERVICE)
    assert client.wait_for_service(timeout_sec=30.0), processes.output(oracle)
    ros_probe.responses_reach(client, 30.0)
    answer = _ask(ros_probe, client, 'drawer')
    assert not answer.success and answer.message.startswith('probe of drawer rejected: no joint state of it yet')
    publish_until_ready(ros_probe, lambda: states.publish(JointState(name=['drawer', 'key'], position=[0.1, 0.2])),
                        'oracle_node')
    answer = _ask(ros_probe, client, 'drawer')
    assert not answer.success
    assert answer.message == 'probe of drawer rejected: /nobody/moves not available after 0.5 s'


def test_probe_oracle_needs_the_world(processes) -> None:
    proc = processes.start([ORACLE, '--ros-args', '-p', 'backend:=probe'], name='oracle_probe')
    assert wait_until(lambda: proc.poll() is not None, 30.0)
    assert proc.returncode == 2
    assert 'backend probe: the world parameter must name the world' in processes.output(proc)
