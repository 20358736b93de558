"""Which robot the graph talks to, and the one table of what that changes: extra nodes and wiring parameters.

`gripper`: fake_pr2 moves and reports the furniture joints itself (joint_states, fake_pr2/move_joints).
`pr2`: fake_pr2 simulates the whole PR2 holding the furniture and publishes only the robot's own
topics; proprioception_node turns them into furniture/joint_states (positions by forward kinematics,
efforts from the projected wrist wrench) and arm_mover serves arm_mover/move_joints with the arm.
`jointdep explore --robot` and the launch file's `robot:=` both read this table; the gripper's
values are the nodes' defaults, so a node started without them is wired for the gripper.
No ROS import here: the launch file imports it before any node exists.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from types import MappingProxyType

from jointdep_node.names import ARM_MOVE, FELT, JOINT_STATES, SIM_MOVE

__all__ = ['ROBOT_NODES', 'WIRING', 'Robot', 'robot_nodes', 'wiring', 'wiring_choices']


class Robot(enum.StrEnum):
    """The robot fake_pr2 simulates (its `robot` parameter) and the graph is wired for."""

    GRIPPER = 'gripper'
    PR2 = 'pr2'


# Nodes started only for a robot, in start order (after fake_pr2, before the rest of the graph).
ROBOT_NODES: Mapping[Robot, tuple[str, ...]] = MappingProxyType({
    Robot.GRIPPER: (),
    Robot.PR2: ('proprioception_node', 'arm_mover'),
})

# node -> parameter -> value per robot. cpd_node reads efforts (the projected wrench) in both, so it
# never subscribes to the 1 kHz F/T stream; no node is ever wired to fake_pr2's ground-truth topic.
WIRING: Mapping[str, Mapping[str, Mapping[Robot, str]]] = MappingProxyType({
    'fake_pr2': {'robot': {Robot.GRIPPER: 'gripper', Robot.PR2: 'pr2'}},
    'cpd_node': {'joint_states_topic': {Robot.GRIPPER: JOINT_STATES, Robot.PR2: FELT},
                 'force_mode': {Robot.GRIPPER: 'effort', Robot.PR2: 'effort'}},
    'maxce_node': {'joint_states_topic': {Robot.GRIPPER: JOINT_STATES, Robot.PR2: FELT},
                   'move_action': {Robot.GRIPPER: SIM_MOVE, Robot.PR2: ARM_MOVE}},
    'oracle_node': {'joint_states_topic': {Robot.GRIPPER: JOINT_STATES, Robot.PR2: FELT},
                    'move_action': {Robot.GRIPPER: SIM_MOVE, Robot.PR2: ARM_MOVE}},
})


def robot_nodes(robot: Robot) -> tuple[str, ...]:
    """The executables (package jointdep_ros) only `robot` needs, in start order."""
    return ROBOT_NODES[Robot(robot)]


def wiring(robot: Robot, node: str) -> dict[str, str]:
    """The parameters that wire `node` (an executable name) to `robot`; {} for a node the robot does not change."""
    return {name: values[Robot(robot)] for name, values in WIRING.get(node, {}).items()}


def wiring_choices(node: str) -> dict[str, dict[str, str]]:
    """parameter -> {robot name: value} of `node`, for a launch file's per-robot substitutions."""
    return {name: {str(robot): value for robot, value in values.items()}
            for name, values in WIRING.get(node, {}).items()}
