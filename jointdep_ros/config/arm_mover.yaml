# arm_mover: MoveJoints for the held furniture joints, carried out by the arm (ROS 2 parameter file).
# Names are relative: resolved in the node's namespace.
arm_mover:
  ros__parameters:
    world: pr2_cabinet                              # built-in world or world YAML file with a grasp entry
    robot_joint_states_topic: joint_states          # the robot's sensor_msgs/JointState
    robot_description_topic: robot_description      # std_msgs/String URDF, transient local
    furniture_joint_states_topic: furniture/joint_states   # proprioception_node's felt furniture joints
    tool_frame: r_gripper_tool_frame                # URDF frame on the grasp point
    sensor_frame: r_wrist_roll_link                 # URDF frame the wrench is measured in
    hand_joint: r_wrist_roll_joint                  # everything beyond this joint is the hand the sensor carries
    calibration: ""                                 # furniture at the first robot state, "key=1.4, ..." ("": lower limits)
    action_name: arm_mover/move_joints              # jointdep_msgs/action/MoveJoints served
    trajectory_topic: r_arm_controller/joint_trajectory   # trajectory_msgs/JointTrajectory (joint trajectory controller)
    arm_joints: [r_shoulder_pan_joint, r_shoulder_lift_joint, r_upper_arm_roll_joint, r_elbow_flex_joint,
                 r_forearm_roll_joint, r_wrist_flex_joint, r_wrist_roll_joint]
    roll_joint: r_wrist_roll_joint                  # the wrist roll that turns a joint held on its axis
    force_limit: 40.0                               # [N] a moving prismatic joint pushed harder is blocked
    torque_limit: 4.0                               # [N m] a moving revolute joint pushed harder is blocked
    linear_velocity: 0.15                           # [m/s] default average speed of a prismatic joint
    angular_velocity: 1.5                           # [rad/s] default average speed of a revolute joint
    linear_tolerance: 0.001                         # [m] within this of the target: reached
    angular_tolerance: 0.008726646259971648         # [rad] 0.5 degree: within this of the target, reached
    settle_time: 0.5                                # [s] after the trajectory, to come within tolerance
    block_time: 0.02                                # [s] the effort stays beyond its limit this long: blocked
    timeout: 120.0                                  # [s, wall] a motion taking longer is given up
    feedback_period: 0.1                            # [s, wall] between feedback messages
    rest_time: 0.05                                 # [s] the arm still this long (robot time) before a motion is planned
    rest_wait: 5.0                                  # [s] at most this long (robot time); then planned from where it is
    warn_period: 5.0                                # [s] between warnings about rejected inputs of one kind on one topic
    stamp_horizon: 600.0                            # [s] a stream leaping further ahead starts a new one (a lone stray: dropped)
