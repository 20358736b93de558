"""fake_pr2's parameters for `robot: pr2` and the arm constants they name, light to import.

fake_pr2 declares these whatever its robot; the whole-PR2 simulation behind them (pr2_fake, pr2_robot:
pybullet's PR2 and scipy's rotations) is imported only when `robot: pr2` asks for it.
"""

from __future__ import annotations

from jointdep_node.names import ARM_TRAJECTORY, GROUND_TRUTH, ROBOT_DESCRIPTION
from jointdep_node.parameters import Spec, one_of, positive, topic_name

__all__ = ['ARM_JOINTS', 'GROUND_TRUTH', 'PATH_TOLERANCE', 'PR2_PARAMETERS', 'PR2_TOPICS', 'ROBOTS']

ARM_JOINTS = ('r_shoulder_pan_joint', 'r_shoulder_lift_joint', 'r_upper_arm_roll_joint', 'r_elbow_flex_joint',
              'r_forearm_roll_joint', 'r_wrist_flex_joint', 'r_wrist_roll_joint')
# most tracking error per arm joint while a trajectory runs before the controller aborts it [rad]
PATH_TOLERANCE = dict(zip(ARM_JOINTS, (0.002, 0.002, 0.002, 0.002, 0.002, 0.002, 0.02)))
ROBOTS = ('gripper', 'pr2')
# topic parameters of robot: pr2 (relative names, resolved in the node's namespace)
PR2_TOPICS = {
    'trajectory_topic': (ARM_TRAJECTORY, 'trajectory_msgs/JointTrajectory of the right arm taken'),
    'robot_description_topic': (ROBOT_DESCRIPTION, 'std_msgs/String with the URDF, transient local'),
    'ground_truth_topic': (GROUND_TRUTH, "sensor_msgs/JointState of the furniture's true configuration (tests only)"),
}


# fake_pr2's parameters for the whole robot (its own parameters keep their meaning: `joint_states_topic` then
# carries the robot's joints; noise, bias and seed are the F/T sensor's; MoveJoints goals go to arm_mover)
PR2_PARAMETERS: dict[str, Spec] = {
    'robot': Spec('gripper', 'gripper: the floating PR2 gripper, furniture joints on joint_states; pr2: the whole PR2 '
                  'holding the grasp, its own joints on joint_states', one_of(*ROBOTS), read_only=True),
    **{name: Spec(default, description, topic_name, read_only=True)
       for name, (default, description) in PR2_TOPICS.items()},
    # the joint trajectory controller's path tolerances, named as ros2_control's constraints.<joint>.trajectory
    **{f'constraints.{joint}.trajectory': Spec(
        PATH_TOLERANCE[joint], f'tracking error of {joint} that aborts a running trajectory and holds the arm [rad]',
        positive, read_only=True) for joint in ARM_JOINTS},
}
