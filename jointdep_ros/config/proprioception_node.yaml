# proprioception_node: furniture joint states from the robot's joints, URDF, wrist wrench and the world's grasp
# (ROS 2 parameter file). Names are relative: resolved in the node's namespace.
proprioception_node:
  ros__parameters:
    world: pr2_cabinet                              # built-in world or world YAML file with a grasp entry
    robot_joint_states_topic: joint_states          # the robot's sensor_msgs/JointState (ros2_control's broadcaster)
    robot_description_topic: robot_description      # std_msgs/String URDF, transient local (robot_state_publisher)
    wrench_topic: ft/r_gripper_motor                # geometry_msgs/WrenchStamped of the wrist F/T sensor
    furniture_joint_states_topic: furniture/joint_states   # published: the held furniture joints
    tool_frame: r_gripper_tool_frame                # URDF frame on the grasp point
    sensor_frame: r_wrist_roll_link                 # URDF frame the wrench is measured in
    hand_joint: r_wrist_roll_joint                  # everything beyond this joint is the hand the sensor carries
    calibration: ""                                 # furniture at the first robot state, "key=1.4, ..." ("": lower limits)
    catch_up_time: 3.0                              # [s, wall] a state waits this long for its wrench samples
    warn_period: 5.0                                # [s] between warnings about rejected inputs of one kind on one topic
    stamp_horizon: 600.0                            # [s] a stream leaping further ahead starts a new one (a lone stray: dropped)
