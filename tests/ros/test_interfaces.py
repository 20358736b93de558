"""Every jointdep_msgs type imports and crosses a process boundary with every field preserved."""

from __future__ import annotations

import sys
from pathlib import Path

from rclpy.action import ActionClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.srv import QueryLockingState

sys.path.insert(0, str(Path(__file__).parent))
import interface_peer  # noqa: E402

PEER = Path(__file__).with_name('interface_peer.py')
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_every_message_type_crosses_processes_with_every_field(processes, ros_probe) -> None:
    processes.start([sys.executable, str(PEER)], name='peer')
    expected = interface_peer.samples()
    received: dict[str, object] = {}
    for name, msg in expected.items():
        ros_probe.node.create_subscription(type(msg), f'peer/{name}',
                                           lambda m, n=name: received.__setitem__(n, m), LATCHED)
    assert ros_probe.spin_until(lambda: len(received) == len(expected), 20.0), sorted(received)
    for name, msg in expected.items():
        assert received[name] == msg, name


def test_service_request_and_response_cross_processes(processes, ros_probe) -> None:
    processes.start([sys.executable, str(PEER)], name='peer')
    client = ros_probe.node.create_client(QueryLockingState, 'peer/query')
    assert client.wait_for_service(timeout_sec=20.0)
    response = ros_probe.call(client, QueryLockingState.Request(joint='drawer'), 10.0)
    assert response == interface_peer.answer('drawer')


def test_action_goal_feedback_and_result_cross_processes(processes, ros_probe) -> None:
    processes.start([sys.executable, str(PEER)], name='peer')
    client = ActionClient(ros_probe.node, MoveJoints, 'peer/move')
    assert client.wait_for_server(timeout_sec=20.0)
    goal = MoveJoints.Goal(names=['key', 'drawer'], positions=[1.5, 0.25], max_velocity=0.5)
    feedback: list[MoveJoints.Feedback] = []
    # a goal is a service request too: one whose response Fast DDS dropped (not matched yet) is sent again; the
    # peer serves every copy alike
    handle = ros_probe.first_answer(lambda: client.send_goal_async(goal, lambda fb: feedback.append(fb.feedback)),
                                    30.0, 'goal response')[0].result()
    assert handle.accepted
    result = ros_probe.wait_future(handle.get_result_async(), 10.0).result
    expected_feedback, expected_result = interface_peer.outcome(goal)
    assert result == expected_result
    assert ros_probe.spin_until(lambda: bool(feedback), 30.0)  # feedback is a topic: it may trail the result
    assert feedback[0] == expected_feedback
