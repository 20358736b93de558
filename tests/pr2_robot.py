"""A PR2 played by a test: its URDF, joint states and wrist wrench, stamped by a clock the test sets.

Shared by the tests that drive proprioception_node and arm_mover without a simulator
(tests/ros/test_bad_input_pr2.py, test_arm_mover_rest.py).
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import WrenchStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from bad_messages import state_msg, wrench_msg
from jointdep_core.kinematics import PR2_RIGHT_ARM, RobotModel
from jointdep_ros.proprioception_node import description_qos
from jointdep_sim.pr2_description import robot_description

__all__ = ['POSTURE', 'URDF', 'Robot', 'good_robot']

URDF = robot_description()
# an arm posture that holds pr2_cabinet's key (as in tests/core/test_kinematics.py), torso half up
POSTURE = dict(zip(PR2_RIGHT_ARM, (0.0, 0.3, -1.57, -1.5, 1.57, -0.3, 0.0)), torso_lift_joint=0.2)


def good_robot() -> dict[str, float]:
    """Every movable PR2 joint: the posture's, others at 0 or the nearest limit."""
    model = RobotModel(URDF)
    positions = {}
    for name in model.joint_names:
        lower, upper = model.limits(name)
        positions[name] = POSTURE.get(name, min(max(0.0, lower), upper))
    return positions


class Robot:
    """The PR2's publishers (and the felt furniture's, as proprioception_node would publish it) on one probe."""

    def __init__(self, probe: Any) -> None:
        deep = QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE)
        self.description = probe.node.create_publisher(String, 'robot_description', description_qos())
        self.states = probe.node.create_publisher(JointState, 'joint_states', deep)
        self.wrenches = probe.node.create_publisher(WrenchStamped, 'ft/r_gripper_motor', deep)
        self.felt = probe.node.create_publisher(JointState, 'furniture/joint_states', deep)
        self.positions = good_robot()
        self.t = 100.0
        self.stamps: list[float] = []       # of every good robot state published
        self.force = (0.0, 0.0, 0.0)
        self.torque = (0.0, 0.0, 0.0)

    def state(self, t: float) -> JointState:
        return state_msg(list(self.positions), list(self.positions.values()), t=t)

    def step(self) -> None:
        """One good robot state and the F/T sample just after it (which releases it), 10 ms on."""
        self.states.publish(self.state(self.t))
        self.wrenches.publish(wrench_msg(self.t + 5e-4, self.force, self.torque))
        self.stamps.append(round(self.t, 6))
        self.t += 0.01
