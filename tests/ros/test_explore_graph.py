"""The node graph as a user runs it: two graphs side by side, a reset, a resumed log, motions that say nothing."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from action_msgs.srv import CancelGoal
from rclpy.action import CancelResponse
from rclpy.task import Future
from std_srvs.srv import Trigger

from jointdep_core.explorer import MotionOutcome
from jointdep_core.observation_log import read_observation_log
from jointdep_core.observations import observation_identity
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import MoveServer, Refusal
from jointdep_node.processes import find_executable
from support import ProcessGroup, RosProbe, wait_until

GRAPH = ('fake_pr2', 'cpd_node', 'belief_node', 'oracle_node', 'maxce_node')


def _explore(processes: ProcessGroup, tmp_path: Path, name: str, *args: str):
    """Start `jointdep explore` at 10 x real time with its record in `<name>.json`."""
    return processes.start(['jointdep', 'explore', '--rate', '10', '--json', str(tmp_path / f'{name}.json'),
                            '--run-dir', str(tmp_path / name), *args], name=name)


def _finished(processes: ProcessGroup, proc: Any, tmp_path: Path, name: str) -> dict[str, Any]:
    assert wait_until(lambda: proc.poll() is not None, 600.0), processes.output(proc)
    assert proc.returncode == 0, processes.output(proc)
    return json.loads((tmp_path / f'{name}.json').read_text())


def _log(record: dict[str, Any]) -> list[Any]:
    return list(read_observation_log(record['final']['log']).observations)


def test_two_graphs_in_two_namespaces_on_one_domain_each_learn_their_own_world(
        processes, ros_namespace: str, tmp_path: Path) -> None:
    first = _explore(processes, tmp_path, 'cabinet', '--world', 'pr2_cabinet', '--actions', '8',
                     '--namespace', f'{ros_namespace}/cabinet')
    second = _explore(processes, tmp_path, 'cupboard', '--world', 'cupboard_with_lock', '--actions', '8',
                      '--namespace', f'{ros_namespace}/cupboard')
    records = {'cabinet': _finished(processes, first, tmp_path, 'cabinet'),
               'cupboard': _finished(processes, second, tmp_path, 'cupboard')}
    for proc in (first, second):        # `jointdep explore` says when each node of its graph is ready (~/ready)
        output = processes.output(proc)
        assert all(f'ready      {node}\n' in output for node in GRAPH), output[-3000:]
    for name, record in records.items():
        joints = set(record['truth'])
        assert set(record['final']['belief']) == joints
        assert record['final']['correct'] == len(joints), record['final']['learned']
        log = _log(record)
        assert {o.exploration for o in log} == {record['exploration']}
        assert all(o.joint in joints and set(o.positions) == joints for o in log)
        for node in ('belief_node', 'cpd_node', 'maxce_node'):
            text = (tmp_path / name / f'{node}.log').read_text()
            assert 'rejected' not in text and 'dropped' not in text, (name, node, text[-2000:])
    assert set(records['cabinet']['truth']) != set(records['cupboard']['truth'])


def test_a_reset_mid_exploration_starts_a_new_log_and_the_exploration_goes_on(processes, ros_probe: RosProbe,
                                                                              tmp_path: Path) -> None:
    log = tmp_path / 'reset' / 'observations.jsonl'
    proc = _explore(processes, tmp_path, 'reset', '--world', 'pr2_cabinet', '--actions', '10', '--log', str(log))
    assert wait_until(lambda: log.exists() and len(log.read_text().splitlines()) >= 5, 300.0), processes.output(proc)
    client = ros_probe.node.create_client(Trigger, 'jointdep/reset')
    assert client.wait_for_service(timeout_sec=60.0)
    answer = ros_probe.wait_future(client.call_async(Trigger.Request()), 30.0)
    assert answer.success, answer.message
    record = _finished(processes, proc, tmp_path, 'reset')
    archived = list(read_observation_log(tmp_path / 'reset' / 'observations.1.jsonl').observations)
    after = _log(record)
    assert len(archived) >= 5 and after, (len(archived), len(after))
    assert max(o.step for o in archived) < min(o.step for o in after)   # nothing before the reset came back
    assert max(o.step for o in after) == 10
    assert record['final']['observations'] >= len(after)


def test_a_second_run_over_the_log_of_a_first_one_continues_after_its_last_step(processes, tmp_path: Path) -> None:
    log = tmp_path / 'shared.jsonl'
    first = _explore(processes, tmp_path, 'resume', '--world', 'pr2_cabinet', '--actions', '4', '--log', str(log))
    _finished(processes, first, tmp_path, 'resume')
    before = list(read_observation_log(log).observations)
    assert max(o.step for o in before) == 4
    again = _explore(processes, tmp_path, 'resume', '--world', 'pr2_cabinet', '--actions', '8', '--log', str(log),
                     '--resume')
    record = _finished(processes, again, tmp_path, 'resume')
    observations = list(read_observation_log(log).observations)
    identities = [observation_identity(o) for o in observations]
    assert len(identities) == len(set(identities)) and observations[:len(before)] == before
    assert [o.step for o in observations if o.source == 'sweep'] == [0, 0]          # one sweep, by the first run
    assert sorted({o.step for o in observations if o.source == 'sim'}) == list(range(1, 9))
    assert {o.exploration for o in observations} == {before[0].exploration} == {record['exploration']}
    assert record['final']['belief']['drawer']['key'] > 0.5


def test_rejected_and_cancelled_motions_add_no_observation(processes: ProcessGroup, ros_probe: RosProbe,
                                                           tmp_path: Path) -> None:
    """maxce_node against a MoveJoints server in this process that rejects every second goal at the goal response
    (the reason on its refusals topic); the others wait until this test cancels them (a cancel of all goals, as
    another client could send)."""
    answers: list[str] = []
    decided: list[bool] = []          # whether each goal naming a joint was rejected
    cancel_requested: list[Future] = []

    def on_cancel(_handle: Any) -> CancelResponse:
        for future in cancel_requested:
            if not future.done():
                future.set_result(True)
        return CancelResponse.ACCEPT

    def decide(goal: Any) -> Refusal | None:
        if not goal.names:             # the client's handshake
            return Refusal(MotionOutcome.REJECTED_INVALID, 'names is empty (test)')
        decided.append(len(decided) % 2 == 0)
        if not decided[-1]:
            return None
        answers.append('rejected')
        return Refusal(MotionOutcome.REJECTED_LIMITS, 'outside its limits (test)')

    async def execute(handle: Any) -> MoveJoints.Result:
        names = list(handle.request.names)
        answers.append('waiting')
        waiting = Future()
        cancel_requested.append(waiting)
        await waiting
        answers[-1] = 'cancelled'
        handle.canceled()
        return MoveJoints.Result(outcome=MoveJoints.Result.CANCELLED, reached=False, achieved=[0.0] * len(names),
                                 message='cancelled (test)')

    MoveServer(ros_probe.node, 'test_mover/move_joints', execute, decide, cancel_callback=on_cancel)
    cancel = ros_probe.node.create_client(CancelGoal, 'test_mover/move_joints/_action/cancel_goal')
    log = tmp_path / 'obs.jsonl'
    processes.start([str(find_executable('jointdep_sim', 'fake_pr2')), '--ros-args', '-p', 'rate:=10.0'],
                    name='fake_pr2')
    processes.start([str(find_executable('jointdep_ros', 'belief_node')), '--ros-args', '-p', f'log:={log}',
                     '-p', 'use_changepoints:=false'], name='belief_node')
    processes.start([str(find_executable('jointdep_ros', 'oracle_node')), '--ros-args'], name='oracle_node')
    maxce = processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                             '-p', 'move_action:=test_mover/move_joints', '-p', 'max_actions:=4',
                             '-p', 'use_sim_time:=true'], name='maxce_node')
    while maxce.poll() is None:
        assert ros_probe.spin_until(lambda: maxce.poll() is not None or answers[-1:] == ['waiting'], 300.0), \
            processes.output(maxce)
        if answers[-1:] == ['waiting']:
            ros_probe.wait_future(cancel.call_async(CancelGoal.Request()), 30.0)   # zero id and stamp: all goals
            assert ros_probe.spin_until(lambda: answers[-1] == 'cancelled', 30.0)
    assert maxce.returncode == 0, processes.output(maxce)
    observations = list(read_observation_log(log).observations)
    assert answers.count('rejected') >= 2 and answers.count('cancelled') >= 2, answers
    assert [o.source for o in observations if o.source != 'sim'] == []          # no sweep and no failed motion
    assert sorted(o.step for o in observations) == [1, 2, 3, 4]                # only the oracle's answers
    output = processes.output(maxce)
    assert 'rejected_limits (outside its limits (test)); no observation is made of it' in output     # its reason
    assert 'cancelled' in output
