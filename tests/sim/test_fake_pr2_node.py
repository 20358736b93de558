"""fake_pr2 as a process: topic rates measured from this process, MoveJoints, cancel, the locking-state truth."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import pytest
from action_msgs.msg import GoalStatus
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import WrenchStamped
from jointdep_core.world import load_world
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState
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
    return probe.wait_future(client.call_async(QueryLockingState.Request(joint=joint)), 10.0)


def test_fake_pr2_streams_in_real_time_moves_and_tells_the_truth(processes: ProcessGroup, probe: RosProbe) -> None:
    proc = processes.start([EXECUTABLE, '--ros-args', '-p', 'world:=pr2_cabinet'])
    stamps: dict[str, list[float]] = {'states': [], 'wrench': []}
    frames: set[str] = set()
    last_state: list[JointState] = []

    def on_state(message: JointState) -> None:
        stamps['states'].append(time.monotonic())
        last_state[:] = [message]

    def on_wrench(message: WrenchStamped) -> None:
        stamps['wrench'].append(time.monotonic())
        frames.add(message.header.frame_id)

    probe.node.create_subscription(JointState, '/joint_states', on_state, 100)
    probe.node.create_subscription(WrenchStamped, '/ft/r_gripper_motor', on_wrench, 1000)
    assert probe.spin_until(lambda: stamps['states'] and stamps['wrench'], 30.0), processes.output(proc)
    probe.spin_until(lambda: False, 1.0)
    start = time.monotonic()
    probe.spin_until(lambda: False, 5.0)
    seconds = time.monotonic() - start
    states = sum(start <= t < start + seconds for t in stamps['states']) / seconds
    wrenches = sum(start <= t < start + seconds for t in stamps['wrench']) / seconds
    print(f'measured over {seconds:.2f} s: /joint_states {states:.1f} Hz, /ft/r_gripper_motor {wrenches:.1f} Hz')
    assert 95.0 <= states <= 105.0
    assert wrenches >= 950.0
    assert frames == {'r_wrist_roll_link'}
    assert list(last_state[0].name) == ['drawer', 'key'] and len(last_state[0].effort) == 2

    world = load_world('pr2_cabinet')
    mover = ActionClient(probe.node, MoveJoints, '/fake_pr2/move_joints')
    truth = probe.node.create_client(QueryLockingState, '/fake_pr2/locking_state')
    assert mover.wait_for_server(timeout_sec=10.0) and truth.wait_for_service(timeout_sec=10.0)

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

    status, result = _move(probe, mover, ['lid'], [0.1])
    assert status == GoalStatus.STATUS_ABORTED and not result.reached
    assert "unknown joint 'lid'" in result.message
    status, result = _move(probe, mover, ['drawer'], [0.9])
    assert status == GoalStatus.STATUS_ABORTED and 'drawer: target 0.9 is outside its limits' in result.message

    handle = probe.wait_future(mover.send_goal_async(MoveJoints.Goal(names=['key'], positions=[3.0])), 10.0)
    probe.spin_until(lambda: False, 0.4)
    probe.wait_future(handle.cancel_goal_async(), 10.0)
    answer = probe.wait_future(handle.get_result_async(), 10.0)
    assert answer.status == GoalStatus.STATUS_CANCELED and not answer.result.reached
    assert 1.45 < answer.result.achieved[0] < 3.0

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
    assert proc.wait(30) == 1
    output = processes.output(proc)
    assert 'broken.yaml' in output and 'lid' in output and 'ERROR' in output


def test_a_bad_parameter_value_is_logged_and_exits_non_zero(processes: ProcessGroup) -> None:
    proc = processes.start([EXECUTABLE, '--ros-args', '-p', 'wrench_rate:=5000.0'])
    assert proc.wait(30) == 1
    assert 'wrench_rate=5000.0: above the physics rate 1000 Hz' in processes.output(proc)
