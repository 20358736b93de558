# cpd_node: segment borders per joint from the wrist F/T signal (ROS 2 parameter file).
cpd_node:
  ros__parameters:
    world: pr2_cabinet
    joint_states_topic: joint_states
    wrench_topic: ft/r_gripper_motor   # only read with force_mode sum
    force_mode: effort                 # effort: the wrench projected on the joint (joint_states effort); sum: the paper's PR2
    moving_speed: 0.01                 # [rad/s or m/s]
    settle_time: 0.15                  # [s]
    min_samples: 20                    # joint-state samples (100 Hz)
    catch_up_time: 2.0                 # [s] force_mode sum: joint states held back for late wrench samples
    warn_period: 5.0                   # [s]
    stamp_horizon: 600.0               # [s] a stream leaping further ahead starts a new one (a lone stray: dropped)
    journal: ""                        # motion journal relearned at start ("" none; jointdep explore: next to the log)
