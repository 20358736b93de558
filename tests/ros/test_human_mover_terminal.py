"""human_mover: tells the person where to move, waits for Enter, returns the configuration from joint_states."""

from __future__ import annotations

import math
import subprocess

import pytest
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState

from jointdep_core.explorer import MotionOutcome
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import Refusal, Refusals, ended
from jointdep_node.processes import find_executable
from support import wait_until
from waits import publish_until, publish_until_ready, wait_for_log

MOVER = str(find_executable('jointdep_ros', 'human_mover'))


def _state(drawer: float, key: float) -> JointState:
    return JointState(name=['drawer', 'key'], position=[drawer, key])


def _setup(processes, ros_probe, *ros_args: str, prefix: str = ''):
    """A human_mover ready (it heard joint states: drawer 0, key 0), a publisher and a client.

    `prefix` ('cabinet1/') is where the mover's names are, relative to the test's namespace.
    """
    proc = processes.start([MOVER, '--ros-args', *ros_args], name='human_mover', stdin=subprocess.PIPE)
    states = ros_probe.node.create_publisher(JointState, f'{prefix}joint_states', 10)
    client = ActionClient(ros_probe.node, MoveJoints, f'{prefix}human_mover/move_joints')
    assert client.wait_for_server(timeout_sec=30.0), processes.output(proc)
    ros_probe.goal_responses_reach(client, 30.0)   # refused: no joint named
    publish_until_ready(ros_probe, lambda: states.publish(_state(0.0, 0.0)), f'{prefix}human_mover')
    return proc, states, client


def _say(proc, text: str) -> None:
    proc.stdin.write(text.encode())
    proc.stdin.flush()


def _send(ros_probe, client, names: list[str], positions: list[float], feedback: list | None = None):
    callback = None if feedback is None else (lambda message: feedback.append(list(message.feedback.current)))
    return ros_probe.wait_future(client.send_goal_async(MoveJoints.Goal(names=names, positions=positions),
                                                        feedback_callback=callback), 10.0)


def _prompt(processes, proc, ros_probe, text: str, after: int = 0) -> int:
    return wait_for_log(lambda: processes.output(proc), text, spin=ros_probe.spin_until, after=after).end()


def test_human_mover_returns_the_configuration_the_person_reached(processes, ros_probe) -> None:
    proc, states, client = _setup(processes, ros_probe)
    feedback: list[list[float]] = []
    handle = _send(ros_probe, client, ['key'], [1.4], feedback)
    assert handle.accepted
    result_future = handle.get_result_async()
    end = _prompt(processes, proc, ros_probe, r"move 'key' to 1\.4000 \(now 0\.0000\)")
    _say(proc, 'what?\n')
    _prompt(processes, proc, ros_probe, 'please press Enter', after=end)
    # the person moved the key: publish until the mover's own feedback shows it has seen the new position
    publish_until(ros_probe, lambda: states.publish(_state(0.0, 1.41)),
                  lambda: feedback and feedback[-1] == pytest.approx([1.41]))
    _say(proc, '\n')
    result = ros_probe.wait_future(result_future, 10.0).result
    assert result.reached and result.outcome == MoveJoints.Result.REACHED
    assert list(result.achieved) == pytest.approx([1.41])


def test_human_mover_reports_blocked_when_the_person_says_it_does_not_move(processes, ros_probe) -> None:
    proc, _, client = _setup(processes, ros_probe)
    refusals = Refusals(ros_probe.node, 'human_mover/move_joints')
    handle = _send(ros_probe, client, ['drawer'], [0.3])
    result_future = handle.get_result_async()
    _prompt(processes, proc, ros_probe, r"move 'drawer' to 0\.3000")
    # the person is busy with the drawer: another goal is rejected at the goal response
    assert ros_probe.rejected(client, refusals, MoveJoints.Goal(names=['key'], positions=[1.0]), 10.0) == \
        Refusal(MotionOutcome.REJECTED_BUSY, 'another motion is in progress')
    _say(proc, 'fail\n')
    answer = ros_probe.wait_future(result_future, 10.0)
    result = answer.result
    assert not result.reached and ended(answer.status, result) is MotionOutcome.BLOCKED     # ABORTED
    assert list(result.achieved) == pytest.approx([0.0])
    assert 'drawer not within 0.02 of the target (the person reported it does not move)' == result.message


def test_a_confirmed_motion_that_ended_off_target_is_not_lock_evidence(processes, ros_probe) -> None:
    proc, _, client = _setup(processes, ros_probe)
    result_future = _send(ros_probe, client, ['drawer'], [0.3]).get_result_async()
    _prompt(processes, proc, ros_probe, r"move 'drawer' to 0\.3000")
    _say(proc, 'done\n')
    result = ros_probe.wait_future(result_future, 10.0).result
    assert not result.reached and result.outcome == MoveJoints.Result.TIMED_OUT
    assert result.message == 'drawer not within 0.02 of the target'


def test_human_mover_aborts_on_eof_and_stops(processes, ros_probe) -> None:
    proc, _, client = _setup(processes, ros_probe)
    result_future = _send(ros_probe, client, ['drawer'], [0.3]).get_result_async()
    _prompt(processes, proc, ros_probe, r"move 'drawer' to 0\.3000")
    proc.stdin.close()
    result = ros_probe.wait_future(result_future, 10.0).result
    assert not result.reached and result.outcome == MoveJoints.Result.TIMED_OUT
    assert result.message == 'no confirmation: the input ended (EOF)'
    # nobody is left to move the furniture: the mover says so once and stops instead of failing every goal
    assert wait_until(lambda: proc.poll() is not None, 30.0), processes.output(proc)
    assert proc.returncode == 1, processes.output(proc)
    assert processes.output(proc).count('no more motions can be confirmed; stopping') == 1


def test_human_mover_rejects_goals_it_cannot_give_to_the_person(processes, ros_probe) -> None:
    proc, _, client = _setup(processes, ros_probe, '-p', 'world:=pr2_cabinet')
    refusals = Refusals(ros_probe.node, 'human_mover/move_joints')
    invalid, limits = MotionOutcome.REJECTED_INVALID, MotionOutcome.REJECTED_LIMITS
    goals = [(['lid'], [0.1], invalid, "unknown joint 'lid'; known joints: drawer, key"),
             ([''], [0.1], invalid, "unknown joint ''; known joints: drawer, key"),
             (['drawer', 'drawer'], [0.1, 0.2], invalid, 'a joint is named twice: drawer'),
             (['drawer'], [0.1, 0.2], invalid, 'names (1) and positions (2) differ in length'),
             ([], [], invalid, 'names is empty: nothing to move'),
             (['key'], [math.nan], invalid, 'target of key is not finite'),
             (['drawer'], [2.0], limits, 'target 2 of drawer is outside its limits [0, 0.35]')]
    for names, positions, outcome, reason in goals:
        goal = MoveJoints.Goal(names=names, positions=positions)
        assert ros_probe.rejected(client, refusals, goal, 10.0) == Refusal(outcome, reason)
    assert 'please move the furniture' not in processes.output(proc)


def test_human_mover_needs_a_joint_state_before_it_takes_a_goal(processes, ros_probe) -> None:
    proc = processes.start([MOVER], name='human_mover', stdin=subprocess.PIPE)
    client = ActionClient(ros_probe.node, MoveJoints, 'human_mover/move_joints')
    assert client.wait_for_server(timeout_sec=30.0), processes.output(proc)
    ros_probe.goal_responses_reach(client, 30.0)   # refused: no joint named
    refused = ros_probe.rejected(client, Refusals(ros_probe.node, 'human_mover/move_joints'),
                                 MoveJoints.Goal(names=['drawer'], positions=[0.3]), 10.0)
    assert refused == Refusal(MotionOutcome.REJECTED_INVALID,
                              'no joint state of drawer yet: where it is now is not known')


def test_human_mover_rejects_bad_joint_states_and_keeps_the_last_good_one(processes, ros_probe) -> None:
    proc, states, client = _setup(processes, ros_probe, '-p', 'world:=pr2_cabinet', '-p', 'warn_period:=0.01')
    publish_until(ros_probe, lambda: states.publish(_state(math.inf, 0.5)),
                  lambda: 'position[0] (drawer) is inf, not a finite number' in processes.output(proc))
    publish_until(ros_probe, lambda: states.publish(JointState(name=['key', 'key'], position=[0.5, 0.6])),
                  lambda: "name[1] 'key' appears twice" in processes.output(proc))
    result_future = _send(ros_probe, client, ['key'], [1.0]).get_result_async()
    _prompt(processes, proc, ros_probe, r"move 'key' to 1\.0000 \(now 0\.0000\)")
    _say(proc, 'f\n')
    assert list(ros_probe.wait_future(result_future, 10.0).result.achieved) == [0.0]


def test_human_mover_names_are_relative_so_a_namespace_moves_it(processes, ros_probe, ros_namespace) -> None:
    cabinet = f'{ros_namespace}/cabinet1'
    proc, _, client = _setup(processes, ros_probe, '-r', f'__ns:={cabinet}', prefix='cabinet1/')
    assert f'serving {cabinet}/human_mover/move_joints with joint states from {cabinet}/joint_states' \
        in processes.output(proc)
    result_future = _send(ros_probe, client, ['drawer'], [0.0]).get_result_async()
    _prompt(processes, proc, ros_probe, r"move 'drawer' to 0\.0000")
    _say(proc, '\n')
    assert ros_probe.wait_future(result_future, 10.0).result.reached
