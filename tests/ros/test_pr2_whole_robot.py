"""The whole PR2 over DDS: fake_pr2 robot:=pr2, proprioception_node and arm_mover against the ground truth;
`jointdep explore --robot pr2` learns drawer <- key through them without reading the truth."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from ament_index_python.packages import get_package_prefix
from geometry_msgs.msg import WrenchStamped
from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from jointdep_core.explorer import MotionOutcome
from jointdep_msgs.action import MoveJoints
from jointdep_node.moves import Refusals
from jointdep_node.qos import JOINT_STATE_DEPTH, WRENCH_DEPTH, sensor_qos
from jointdep_node.readiness import ReadinessWatch
from support import ProcessGroup, RosProbe

RESULT = MoveJoints.Result
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
TRUTH = 'ground_truth/furniture_joint_states'
FELT = 'furniture/joint_states'
GRAPH = {'fake_pr2', 'proprioception_node', 'arm_mover', 'cpd_node', 'belief_node', 'oracle_node', 'maxce_node'}
EXPLORE_RATE = 5        # x real time asked of fake_pr2 (a pull on the locked drawer is stopped by its controller)
PULL_FORCE = 150.0      # N: most felt on the locked drawer (the controller's path tolerance trips at about 110 N)


def _exe(package: str, name: str) -> str:
    return str(Path(get_package_prefix(package)) / 'lib' / package / name)


def _seconds(stamp: Any) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def _move(probe: RosProbe, client: ActionClient, targets: dict[str, float]) -> Any:
    goal = MoveJoints.Goal(names=list(targets), positions=list(targets.values()), max_velocity=0.0)
    handle = probe.wait_future(client.send_goal_async(goal), 10.0)
    assert handle.accepted
    return probe.wait_future(handle.get_result_async(), 90.0).result


def test_the_whole_pr2_is_felt_and_moved_through_its_own_joints(processes: ProcessGroup, ros_probe: RosProbe) -> None:
    probe = ros_probe
    fake = processes.start([_exe('jointdep_sim', 'fake_pr2'), '--ros-args', '-p', 'world:=pr2_cabinet',
                            '-p', 'robot:=pr2', '-p', 'rate:=1.0'], name='fake_pr2')
    processes.start([_exe('jointdep_ros', 'proprioception_node')], name='proprioception_node')
    processes.start([_exe('jointdep_ros', 'arm_mover')], name='arm_mover')
    robot: list[JointState] = []
    felt: list[JointState] = []
    truth: dict[float, dict[str, float]] = {}
    wrenches: list[WrenchStamped] = []
    description: list[str] = []
    node = probe.node
    keep = [node.create_subscription(JointState, 'joint_states', lambda m: robot.append(m) if len(robot) < 50
                                     else None, 1000),
            node.create_subscription(JointState, FELT, felt.append, sensor_qos(JOINT_STATE_DEPTH)),
            node.create_subscription(JointState, TRUTH, lambda m: truth.__setitem__(
                round(_seconds(m.header.stamp), 4), dict(zip(m.name, m.position))), sensor_qos(JOINT_STATE_DEPTH)),
            node.create_subscription(WrenchStamped, 'ft/r_gripper_motor',
                                     lambda m: wrenches.append(m) if len(wrenches) < 500 else None,
                                     sensor_qos(WRENCH_DEPTH)),
            node.create_subscription(String, 'robot_description', lambda m: description.append(m.data), LATCHED)]
    client = ActionClient(node, MoveJoints, 'arm_mover/move_joints')
    refusals = Refusals(node, 'arm_mover/move_joints')
    readiness = ReadinessWatch(node, ['fake_pr2', 'proprioception_node', 'arm_mover'])
    assert client.wait_for_server(timeout_sec=30.0), processes.output(fake)
    probe.goal_responses_reach(client, 30.0)       # an empty goal moves nothing
    assert probe.spin_until(lambda: len(felt) > 20 and description and len(wrenches) >= 500
                            and readiness.ready, 120.0), readiness.describe()
    # what a PR2 publishes: its own joints, the wrist wrench with the hand's weight, its URDF
    names = set(robot[-1].name)
    assert {'torso_lift_joint', 'r_shoulder_pan_joint', 'r_wrist_roll_joint', 'r_gripper_l_finger_joint'} <= names
    assert not names & {'drawer', 'key'}
    assert '<robot name="pr2"' in description[0]
    assert {w.header.frame_id for w in wrenches} == {'r_wrist_roll_link'}
    steps = np.diff([_seconds(w.header.stamp) for w in wrenches])
    np.testing.assert_allclose(steps, 1e-3, atol=1e-6)                          # 1 kHz, none lost
    weight = np.mean([[w.wrench.force.x, w.wrench.force.y, w.wrench.force.z] for w in wrenches], axis=0)
    assert np.linalg.norm(weight) > 10.0                                        # 1.46 kg of hand
    assert set(felt[-1].name) == {'drawer', 'key'}
    # the robot's 100 Hz joint states and the 1 kHz wrench are costly for a Python reader that must not fall behind
    # on the two streams it compares (a reader whose queue overflows loses samples, reliable or not): enough seen
    node.destroy_subscription(keep.pop(3))
    node.destroy_subscription(keep.pop(0))
    # the graph's nodes never read the ground truth: only this test subscribes to it
    subscribers = {info.node_name for info in node.get_subscriptions_info_by_topic(TRUTH)}
    assert subscribers == {node.get_name()}, subscribers
    # motions by the arm, with fake_pr2's outcomes
    plan = [({'drawer': 0.2}, RESULT.BLOCKED), ({'key': 1.45}, RESULT.REACHED), ({'drawer': 0.25}, RESULT.REACHED),
            ({'key': 2.5}, RESULT.REACHED), ({'drawer': 0.0}, RESULT.BLOCKED)]
    for targets, outcome in plan:
        result = _move(probe, client, targets)
        assert result.outcome == outcome, (targets, result.message)
        if outcome == RESULT.REACHED:
            assert result.reached
            for (name, target), achieved in zip(targets.items(), result.achieved):
                assert abs(achieved - target) <= (1e-3 if name == 'drawer' else math.radians(0.5))
    # a goal sent as soon as the one before is cancelled waits for that one's release: carried out, not refused busy.
    # The cancelled turn leaves the key anywhere between 2.5 and 2.0, so the next goal lies well away from both:
    # back to 2.5 it was a turn of 0 to 0.5 rad, and one of 0.02 rad ended BLOCKED (the grasp took it up)
    cancelled = probe.wait_future(client.send_goal_async(MoveJoints.Goal(names=['key'], positions=[2.0])), 10.0)
    probe.wait_future(cancelled.cancel_goal_async(), 10.0)
    after = _move(probe, client, {'key': 1.45})
    assert after.outcome == RESULT.REACHED, after.message
    assert probe.wait_future(cancelled.get_result_async(), 90.0).result.outcome in (RESULT.CANCELLED, RESULT.REACHED)
    # rejected at the goal response, the reason on the refusals topic
    refused = probe.rejected(client, refusals, MoveJoints.Goal(names=['lid'], positions=[0.1]), 10.0)
    assert refused.outcome is MotionOutcome.REJECTED_INVALID and "unknown joint 'lid'" in refused.message, refused
    refused = probe.rejected(client, refusals, MoveJoints.Goal(names=['key'], positions=[4.0]), 10.0)
    assert refused.outcome is MotionOutcome.REJECTED_LIMITS and 'outside its limits' in refused.message, refused
    # every felt state up to the last one has its truth sample (both streams are read in full, however late)
    assert probe.spin_until(lambda: round(_seconds(felt[-1].header.stamp), 4) in truth, 60.0)
    # the felt furniture against the simulator's truth at the same stamps, throughout: from the first truth sample
    # on, since the two subscriptions match their publishers (two processes) up to seconds apart
    first = min(truth)
    compared = [state for state in felt if round(_seconds(state.header.stamp), 4) >= first]
    errors = []
    for state in compared:
        true = truth.get(round(_seconds(state.header.stamp), 4))
        if true is not None:
            position = dict(zip(state.name, state.position))
            errors.append((abs(position['drawer'] - true['drawer']), abs(position['key'] - true['key'])))
    assert len(errors) > 0.9 * len(compared) > 500, (len(errors), len(compared), len(felt))
    worst = np.array(errors).max(axis=0)
    assert worst[0] < 1e-3 and worst[1] < math.radians(0.5), worst
    pulled = max(abs(dict(zip(state.name, state.effort))['drawer']) for state in felt)
    assert pulled < PULL_FORCE, pulled
    del keep


@pytest.mark.timeout(420)
def test_explore_with_the_whole_pr2_finds_the_key_locks_the_drawer_and_never_reads_the_truth(
        processes: ProcessGroup, ros_probe: RosProbe, tmp_path: Path) -> None:
    record_file = tmp_path / 'pr2.json'
    explore = processes.start(['jointdep', 'explore', '--world', 'pr2_cabinet', '--robot', 'pr2', '--actions', '8',
                               '--rate', str(EXPLORE_RATE), '--json', str(record_file),
                               '--run-dir', str(tmp_path / 'run')], name='explore')
    node = ros_probe.node
    pulled = [0.0]          # the most felt on the drawer [N]
    keep = node.create_subscription(JointState, FELT, lambda m: pulled.__setitem__(0, max(
        [pulled[0], *(abs(e) for n, e in zip(m.name, m.effort) if n == 'drawer')])), 1000)
    seen: set[str] = set()
    checked = [0]       # graph queries made while the whole graph and the truth's publisher were discovered

    def finished() -> bool:
        names = {name for name, space in node.get_node_names_and_namespaces() if space == ros_probe.namespace}
        seen.update(names)
        readers = {info.node_name for info in node.get_subscriptions_info_by_topic(TRUTH)}
        assert not readers, readers             # nobody in the graph (nor this probe) reads the ground truth
        if GRAPH <= names and node.count_publishers(TRUTH) > 0:
            checked[0] += 1
        return explore.poll() is not None

    assert ros_probe.spin_until(finished, 360.0), processes.output(explore)
    assert explore.returncode == 0, processes.output(explore)
    assert GRAPH <= seen and checked[0] > 0, (seen, checked)
    record = json.loads(record_file.read_text())
    assert record['robot'] == 'pr2' and record['final']['skipped_steps'] == []
    # both joints classified (probability of the true master >= 0.5); not a sharper bound: the felt key position
    # errs by up to 0.5 deg, and MaxCE probes the window's border, where one run logged the key at 1.341 rad
    # unlocking the drawer and at 1.342 rad locking it (drawer <- key 0.80 after 8 actions)
    learned = record['final']['learned']
    assert learned['drawer']['value'] == 'key' and all(entry['correct'] for entry in learned.values()), learned
    assert 0.0 < pulled[0] < PULL_FORCE, pulled
    del keep
