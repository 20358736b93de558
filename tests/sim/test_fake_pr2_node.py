"""fake_pr2 as a process: streams on simulated time, MoveJoints refusals and outcomes, cancel, the locking-state truth.

Goals outside the limits, with an unknown joint or sent while another motion runs are rejected at the goal
response, their reason read from the action's refusals topic; an accepted goal ends SUCCEEDED (reached),
ABORTED (blocked by a lock) or CANCELED, its outcome in the result.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from action_msgs.msg import GoalStatus
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import WrenchStamped
from jointdep_core.world import load_world
from rclpy.action import ActionClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_core.explorer import MotionOutcome
from jointdep_msgs.srv import QueryLockingState
from jointdep_node.moves import Refusal, Refusals, ended
from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, sensor_qos
from support import ProcessGroup, RosProbe

EXECUTABLE = str(Path(get_package_prefix('jointdep_sim')) / 'lib' / 'jointdep_sim' / 'fake_pr2')


@pytest.fixture
def probe(ros_probe: RosProbe) -> RosProbe:
    """The test process's node, on the domain of the fake_pr2 it starts."""
    return ros_probe


def _move(probe: RosProbe, client: ActionClient, names: list[str], positions: list[float],
          feedback: list[Any] | None = None) -> tuple[int, Any]:
    goal = MoveJoints.Goal(names=names, positions=positions, max_velocity=0.0)
    callback = None if feedback is None else feedback.append
    handle = probe.wait_future(client.send_goal_async(goal, feedback_callback=callback), 10.0)
    assert handle.accepted
    answer = probe.wait_future(handle.get_result_async(), 30.0)
    return answer.status, answer.result


def _locking(probe: RosProbe, client: Any, joint: str) -> Any:
    return probe.call(client, QueryLockingState.Request(joint=joint), 10.0)


def test_fake_pr2_streams_on_simulated_time_moves_and_tells_the_truth(processes: ProcessGroup,
                                                                     probe: RosProbe) -> None:
    proc = processes.start([EXECUTABLE, '--ros-args', '-p', 'world:=pr2_cabinet', '-p', 'rate:=2.0'])
    states: list[JointState] = []
    wrenches: list[WrenchStamped] = []
    clocks: list[float] = []
    # queues as deep as the publishers': a Python reader falling behind on a busy machine must not lose samples
    streams = [probe.node.create_subscription(JointState, 'joint_states', states.append,
                                              sensor_qos(JOINT_STATE_DEPTH)),
               probe.node.create_subscription(WrenchStamped, 'ft/r_gripper_motor', wrenches.append,
                                              sensor_qos(WRENCH_DEPTH)),
               probe.node.create_subscription(Clock, 'clock', lambda m: clocks.append(_seconds(m.clock)),
                                              QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))]
    assert probe.spin_until(lambda: len(states) > 50 and len(wrenches) > 500 and len(clocks) > 2, 120.0), \
        processes.output(proc)
    # every joint state is one 10 ms tick of simulated time, every wrench sample one 1 ms physics step; both
    # checked on the second half of what arrived, once the subscriptions are matched (a make test run under
    # load once saw steps of 0.02 s and 1.1 s among the first states)
    later = states[len(states) // 2:]
    state_steps = {round(_seconds(b.header.stamp) - _seconds(a.header.stamp), 6) for a, b in zip(later, later[1:])}
    assert state_steps == {0.01}
    wrench_t = [_seconds(w.header.stamp) for w in wrenches]
    assert all(0.0 < b - a <= 0.0011 for a, b in zip(wrench_t[len(wrench_t) // 2:], wrench_t[len(wrench_t) // 2 + 1:]))
    assert {w.header.frame_id for w in wrenches} == {'r_wrist_roll_link'}
    assert clocks == sorted(clocks) and clocks[-1] > clocks[0]
    assert list(states[-1].name) == ['drawer', 'key'] and len(states[-1].effort) == 2
    for subscription in streams:      # the rest of the test needs this process's executor for the action
        probe.node.destroy_subscription(subscription)

    world = load_world('pr2_cabinet')
    mover = ActionClient(probe.node, MoveJoints, 'fake_pr2/move_joints')
    refusals = Refusals(probe.node, 'fake_pr2/move_joints')
    truth = probe.node.create_client(QueryLockingState, 'fake_pr2/locking_state')
    assert mover.wait_for_server(timeout_sec=10.0) and truth.wait_for_service(timeout_sec=10.0)
    probe.goal_responses_reach(mover, 30.0)        # an empty goal moves nothing

    answer = _locking(probe, truth, 'drawer')
    assert answer.success and answer.locked
    assert world.is_locked('drawer', dict(zip(answer.names, answer.positions, strict=True)))

    feedback: list[Any] = []
    status, result = _move(probe, mover, ['key'], [1.45], feedback)
    assert status == GoalStatus.STATUS_SUCCEEDED and result.reached, result.message
    assert result.achieved[0] == pytest.approx(1.45, abs=0.01)
    assert feedback and 0.0 < feedback[0].feedback.current[0] < 1.45

    answer = _locking(probe, truth, 'drawer')
    configuration = dict(zip(answer.names, answer.positions, strict=True))
    assert answer.success and not answer.locked
    assert configuration['key'] == pytest.approx(result.achieved[0])
    assert not world.is_locked('drawer', configuration)

    status, result = _move(probe, mover, ['drawer'], [0.2])
    assert status == GoalStatus.STATUS_SUCCEEDED and result.achieved[0] == pytest.approx(0.2, abs=2e-3)

    assert probe.rejected(mover, refusals, MoveJoints.Goal(names=['lid'], positions=[0.1]), 10.0) == \
        Refusal(MotionOutcome.REJECTED_INVALID, "unknown joint 'lid'; known joints: drawer, key")
    assert probe.rejected(mover, refusals, MoveJoints.Goal(names=['drawer'], positions=[0.9]), 10.0) == \
        Refusal(MotionOutcome.REJECTED_LIMITS, 'target 0.9 of drawer is outside its limits [0, 0.35]')
    status, result = _move(probe, mover, ['drawer'], [0.2])
    assert ended(status, result) is MotionOutcome.REACHED
    status, result = _move(probe, mover, ['key'], [0.0])
    assert status == GoalStatus.STATUS_SUCCEEDED and result.outcome == MoveJoints.Result.REACHED
    status, result = _move(probe, mover, ['drawer'], [0.3])
    assert status == GoalStatus.STATUS_ABORTED and result.outcome == MoveJoints.Result.BLOCKED
    assert ended(status, result) is MotionOutcome.BLOCKED and not result.reached
    assert result.achieved[0] == pytest.approx(0.2, abs=2e-3)

    # a slow motion (3 rad at 0.05 rad/s: 60 s of simulated time), seen moving: a second goal is rejected as busy,
    # and a cancel stops the first where it is
    moving: list[Any] = []
    handle = probe.wait_future(mover.send_goal_async(MoveJoints.Goal(names=['key'], positions=[3.0], max_velocity=0.05),
                                                     feedback_callback=moving.append), 10.0)
    assert handle.accepted and probe.spin_until(lambda: bool(moving), 30.0)
    assert probe.rejected(mover, refusals, MoveJoints.Goal(names=['key'], positions=[1.0]), 10.0) == \
        Refusal(MotionOutcome.REJECTED_BUSY, 'another motion is in progress')
    probe.wait_future(handle.cancel_goal_async(), 10.0)
    answer = probe.wait_future(handle.get_result_async(), 10.0)
    assert answer.status == GoalStatus.STATUS_CANCELED and not answer.result.reached
    assert answer.result.outcome == MoveJoints.Result.CANCELLED
    assert 0.0 < answer.result.achieved[0] < 3.0

    answer = _locking(probe, truth, 'drawer')
    assert answer.success
    assert answer.locked == world.is_locked('drawer', dict(zip(answer.names, answer.positions, strict=True)))
    answer = _locking(probe, truth, 'lid')
    assert not answer.success and "unknown joint 'lid'" in answer.message
    assert proc.poll() is None
    assert processes.stop(proc) == 0


def test_a_bad_world_file_is_logged_and_exits_non_zero(processes: ProcessGroup, tmp_path: Path) -> None:
    bad = tmp_path / 'broken.yaml'
    bad.write_text('name: broken\njoints:\n  lid: {type: screw, lower: 0, upper: 1, position: [0, 0, 0]}\n',
                   encoding='utf-8')
    proc = processes.start([EXECUTABLE, '--ros-args', '-p', f'world:={bad}'])
    assert proc.wait(30) == 2
    output = processes.output(proc)
    assert 'broken.yaml' in output and 'lid' in output and 'ERROR' in output


def test_a_bad_parameter_value_is_logged_and_exits_non_zero(processes: ProcessGroup) -> None:
    proc = processes.start([EXECUTABLE, '--ros-args', '-p', 'rate:=-1.0'])
    assert proc.wait(30) == 2
    assert 'rate' in processes.output(proc) and 'must be > 0' in processes.output(proc)


def _seconds(stamp: Any) -> float:
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)
