"""The graph's topic, service and action names, defined once (the public interface: docs/nodes.md).

Relative, as the demos' talker names 'chatter', so `-r __ns:=/cabinet1` moves a whole graph; only
`/clock` is absolute, as ROS has it. A node whose name is a parameter takes one of these as the
default.
"""

from __future__ import annotations

__all__ = ['ACTION', 'ARM_MOVE', 'ARM_TRAJECTORY', 'BELIEF', 'BELIEF_LATEST', 'BELIEF_MARKERS', 'BELIEF_STATE',
           'CLOCK', 'FELT', 'GROUND_TRUTH', 'HEARD', 'HUMAN_MOVE', 'JOINT_STATES', 'OBSERVATIONS', 'ORACLE',
           'PROGRESS', 'READY', 'RESET', 'ROBOT_DESCRIPTION', 'SEGMENTS', 'SEGMENTS_LATEST', 'SIM_LOCKING_STATE',
           'SIM_MOVE', 'WRENCH', 'readiness_of', 'refusals_of']

# jointdep's own graph
OBSERVATIONS = 'jointdep/observations'     # LockingObservation: maxce_node -> belief_node
SEGMENTS = 'jointdep/segments'             # JointSegmentation: cpd_node -> belief_node, maxce_node
SEGMENTS_LATEST = 'jointdep/segments/latest'  # SegmentBorders of every joint, the latest only (latched, keep-last 1)
HEARD = 'jointdep/segments/heard'          # HeardJoints: what cpd_node has heard of the joint states (latched)
BELIEF = 'jointdep/belief'                 # DependencyBelief, every revision, latched (BELIEF_HISTORY of them)
BELIEF_LATEST = 'jointdep/belief/latest'   # DependencyBelief, the latest revision only (latched, keep-last 1)
BELIEF_MARKERS = 'jointdep/belief_markers'  # MarkerArray of the belief, latched
BELIEF_STATE = 'jointdep/belief_state'     # GetBeliefState service of belief_node
RESET = 'jointdep/reset'                   # Trigger service of belief_node: a new epoch
ACTION = 'jointdep/action'                 # ExplorationAction: maxce_node's actions, again with the outcome; latched
PROGRESS = 'jointdep/progress'             # ExplorationProgress of maxce_node, the latest only (latched, keep-last 1)
ORACLE = 'jointdep/oracle/query'           # QueryLockingState service of oracle_node
READY = '~/ready'                          # Readiness of every node of the graph, private, latched (keep-last 1)

# the robot and its simulation
JOINT_STATES = 'joint_states'              # sensor_msgs/JointState: the furniture (gripper) or the robot (pr2)
WRENCH = 'ft/r_gripper_motor'              # geometry_msgs/WrenchStamped of the wrist F/T sensor
ROBOT_DESCRIPTION = 'robot_description'    # std_msgs/String URDF, latched
FELT = 'furniture/joint_states'            # proprioception_node's furniture joint states (whole PR2)
ARM_TRAJECTORY = 'r_arm_controller/joint_trajectory'   # trajectory_msgs/JointTrajectory of the right arm
GROUND_TRUTH = 'ground_truth/furniture_joint_states'   # the simulated furniture's true configuration (tests)
CLOCK = '/clock'                           # rosgraph_msgs/Clock of the simulation
SIM_MOVE = 'fake_pr2/move_joints'          # MoveJoints action of fake_pr2
SIM_LOCKING_STATE = 'fake_pr2/locking_state'  # QueryLockingState ground truth of fake_pr2
ARM_MOVE = 'arm_mover/move_joints'         # MoveJoints action of arm_mover (whole PR2)
HUMAN_MOVE = 'human_mover/move_joints'     # MoveJoints action served by a person


def refusals_of(action: str) -> str:
    """The topic next to a MoveJoints action on which its server publishes the goals it rejected (GoalRefusal)."""
    return f'{action}/refusals'


def readiness_of(node: str) -> str:
    """The topic on which node `node` (a name relative to its namespace) publishes its READY, seen from there."""
    return node + READY[1:]
