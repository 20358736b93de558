"""A separate process for the interface round-trip test: publishes, serves and acts on every jointdep type.

Both this peer and the test build their messages with `samples()`, so the test can compare every
field of what crossed the process boundary with what was sent.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.action import ActionServer
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from jointdep_msgs.action import MoveJoints
from jointdep_msgs.msg import (DependencyBelief, ExplorationAction, ExplorationProgress, GoalRefusal, HeardJoints,
                               JointDependency, JointSegmentation, LockingObservation, SegmentBorders)
from jointdep_msgs.srv import QueryLockingState

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
FEEDBACK = 'peer/move/_action/feedback'
FEEDBACK_WAIT = 30.0     # [s] at most, for the client's feedback subscription to be seen


def samples() -> dict[str, object]:
    """One message of every jointdep_msgs type with every field set to a non-default value."""
    seg = JointSegmentation(joint='key', lower=0.0, upper=3.125, bin_width=0.5,
                            border_probability=[0.25, 0.5, 0.75, 0.125, 0.0, 1.0, 0.375], samples=4242)
    seg.header.frame_id = 'world'
    seg.header.stamp.sec, seg.header.stamp.nanosec = 17, 250
    obs = LockingObservation(step=7, joint='drawer', locked=True, names=['key', 'drawer'],
                             positions=[1.5, 0.125], source='sim')
    obs.header.stamp.sec = 3
    dep = JointDependency(joint='drawer', candidates=['key', 'independent'], probability=[0.875, 0.125],
                          entropy=0.376)
    belief = DependencyBelief(observations=9, joints=[dep, JointDependency(joint='key')], entropy_sum=1.5)
    belief.header.frame_id = 'map'
    action = ExplorationAction(step=2, strategy='maxce-plan', names=['key', 'drawer'], target=[1.4, 0.0],
                               moved=['key'], query_joint='drawer', score=0.693, plan_names=['drawer', 'key'],
                               plan_targets=[0.25, 0.5], outcome=ExplorationAction.OUTCOME_NONE)
    refusal = GoalRefusal(outcome=MoveJoints.Result.REJECTED_LIMITS, message='target 0.9 of drawer is outside')
    refusal.goal_id.uuid = list(range(16))
    refusal.header.stamp.sec = 5
    borders = SegmentBorders(revision=12, joints=[seg, JointSegmentation(joint='drawer', motions=3)])
    borders.header.stamp.sec = 6
    progress = ExplorationProgress(revision=4, explorer='/cabinet1/maxce_node', exploration='e1',
                                   phase=ExplorationProgress.FINISHED, step=30, steps=30, belief_revision=77)
    heard = HeardJoints(idle=True, names=['drawer', 'key'], positions=[0.125, 1.5], motions=[2, 5])
    heard.header.stamp.sec, heard.header.stamp.nanosec = 8, 5000
    return {'JointSegmentation': seg, 'LockingObservation': obs, 'JointDependency': dep,
            'DependencyBelief': belief, 'ExplorationAction': action, 'GoalRefusal': refusal,
            'SegmentBorders': borders, 'ExplorationProgress': progress, 'HeardJoints': heard}


def answer(joint: str) -> QueryLockingState.Response:
    """The service response the peer gives for `joint` (every field derived from the request)."""
    return QueryLockingState.Response(success=True, locked=joint == 'drawer', message=f'asked about {joint}',
                                      names=[joint, 'other'], positions=[0.5, -0.25])


def outcome(goal: MoveJoints.Goal) -> tuple[MoveJoints.Feedback, MoveJoints.Result]:
    """The feedback and result the peer sends for `goal` (every field derived from the goal)."""
    feedback = MoveJoints.Feedback(current=[p / 2 for p in goal.positions])
    result = MoveJoints.Result(reached=goal.max_velocity > 0.0, achieved=list(goal.positions),
                               message=','.join(goal.names))
    return feedback, result


class InterfacePeer(Node):
    """Publishes every sample latched, serves the oracle service and the MoveJoints action."""

    def __init__(self) -> None:
        super().__init__('interface_peer')
        self._publishers = []
        for name, msg in samples().items():
            pub = self.create_publisher(type(msg), f'peer/{name}', LATCHED)
            pub.publish(msg)
            self._publishers.append(pub)
        self.create_service(QueryLockingState, 'peer/query', self._query)
        self._action = ActionServer(self, MoveJoints, 'peer/move', self._execute)

    def _query(self, request: QueryLockingState.Request,
               _response: QueryLockingState.Response) -> QueryLockingState.Response:
        return answer(request.joint)

    def _execute(self, handle):  # type: ignore[no-untyped-def]
        feedback, result = outcome(handle.request)
        # feedback is a volatile topic: the client's subscription may not be matched yet when its goal is taken
        deadline = time.monotonic() + FEEDBACK_WAIT
        while self.count_subscribers(FEEDBACK) == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        handle.publish_feedback(feedback)
        handle.succeed()
        return result


def main() -> int:
    """Run the peer until interrupted."""
    rclpy.init()
    node = InterfacePeer()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
