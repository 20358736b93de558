# human_mover: MoveJoints done by a person, read back from joint_states (ROS 2 parameter file).
human_mover:
  ros__parameters:
    action_name: human_mover/move_joints  # relative: resolved in the node's namespace
    joint_states_topic: joint_states
    tolerance: 0.02                    # [rad or m] a joint within this of its target counts as reached
    feedback_period: 0.5               # [s]
    world: ''                          # world name or file to check goals and joint states against ('' = any)
    limit_tolerance: 0.05              # [rad or m] joint states this far outside the limits are clipped
    warn_period: 5.0                   # [s] between warnings about rejected inputs of one kind on one topic
