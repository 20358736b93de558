# human_mover: MoveJoints done by a person, read back from /joint_states (ROS 2 parameter file).
human_mover:
  ros__parameters:
    action_name: /human_mover/move_joints
    joint_states_topic: /joint_states
    tolerance: 0.02                    # [rad or m] a joint within this of its target counts as reached
    feedback_period: 0.5               # [s]
