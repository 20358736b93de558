# cpd_node: segment borders per joint from the wrist F/T stream (ROS 2 parameter file).
cpd_node:
  ros__parameters:
    world: pr2_cabinet
    joint_states_topic: /joint_states
    wrench_topic: /ft/r_gripper_motor
    force_mode: sum                    # sum: the six wrench components (the paper's PR2); effort: /joint_states effort
    moving_speed: 0.01                 # [rad/s or m/s]
    settle_time: 0.15                  # [s]
    min_samples: 50
    buffer_time: 120.0                 # [s]
    catch_up_time: 2.0                 # [s] a finished motion waits this long for late wrench samples
    warn_period: 5.0                   # [s]
