"""A motion cancelled on its timeout is not observed at the configuration from before it.

maxce_node against a MoveJoints server in this process that stops every goal halfway and only ends
it when cancelled: with the cancel's result (the positions it stopped at), or with no result at all,
when maxce_node must read the configuration again from the joint states. Either way the oracle's
answer that follows is logged at where the furniture stands (a whole-PR2 exploration once logged
answers at the position from before a timed-out turn, and learned the drawer independent of the key).
"""

from __future__ import annotations

from typing import Any

import pytest
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.task import Future
from sensor_msgs.msg import JointState

from jointdep_core.observation_log import read_observation_log
from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.processes import find_executable
from support import ProcessGroup, RosProbe

MOVER = 'test_mover/move_joints'
EXIT_WAIT = 120.0     # [s] at most, for maxce_node's one step (2 s of motion timeout, 10 s of cancel wait)


@pytest.mark.parametrize('answer', ['positions', 'nothing'])
def test_the_answer_after_a_timed_out_motion_is_logged_where_the_furniture_stopped(
        answer: str, processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Any) -> None:
    node = ros_probe.node
    stands = {'drawer': 0.0, 'key': 0.0}
    goals: list[dict[str, float]] = []
    cancelled, release = Future(), Future()

    def on_cancel(_handle: Any) -> CancelResponse:
        if not cancelled.done():
            cancelled.set_result(True)
        return CancelResponse.ACCEPT

    async def execute(handle: Any) -> MoveJoints.Result:
        names, targets = list(handle.request.names), list(handle.request.positions)
        goals.append(dict(zip(names, targets)))
        for name, target in zip(names, targets):
            stands[name] = 0.5 * (stands[name] + target)          # stops halfway, and stays there
        await cancelled
        if answer == 'nothing':
            await release                                         # the cancel gets no result
        handle.canceled()
        return MoveJoints.Result(outcome=MoveJoints.Result.CANCELLED, reached=False,
                                 achieved=[stands[name] for name in names], message='stopped halfway (test)')

    def locking_state(_request: Any, response: Any) -> Any:
        response.success, response.locked = True, True
        return response

    ActionServer(node, MoveJoints, MOVER, execute, cancel_callback=on_cancel,
                 goal_callback=lambda goal: GoalResponse.ACCEPT if goal.names else GoalResponse.REJECT)
    node.create_service(QueryLockingState, 'jointdep/oracle/query', locking_state)
    states = node.create_publisher(JointState, 'joint_states', 10)
    node.create_timer(0.05, lambda: states.publish(JointState(name=list(stands), position=list(stands.values()))))
    log = tmp_path / 'obs.jsonl'
    processes.start([str(find_executable('jointdep_ros', 'belief_node')), '--ros-args', '-p', f'log:={log}',
                     '-p', 'use_changepoints:=false'], name='belief_node')
    maxce = processes.start([str(find_executable('jointdep_ros', 'maxce_node')), '--ros-args',
                             '-p', f'move_action:={MOVER}', '-p', 'max_actions:=1', '-p', 'initial_sweep:=false',
                             '-p', 'motion_timeout:=2.0'], name='maxce_node')
    try:
        assert ros_probe.spin_until(lambda: maxce.poll() is not None, EXIT_WAIT), processes.output(maxce)
    finally:
        release.set_result(True)
    assert maxce.returncode == 0, processes.output(maxce)
    assert len(goals) == 1 and cancelled.done(), goals
    logged = read_observation_log(log).observations
    assert [(o.step, o.locked) for o in logged] == [(1, True)], logged      # a timed-out motion is no evidence
    assert logged[0].positions == pytest.approx(stands, abs=1e-9), (logged[0].positions, stands, goals)
    assert any(abs(stands[name] - 0.0) > 1e-3 for name in goals[0]), (stands, goals)   # it did move
    rereading = 'reading the configuration again' in processes.output(maxce)
    assert rereading == (answer == 'nothing'), processes.output(maxce)
