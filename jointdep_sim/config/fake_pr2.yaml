# Parameters of fake_pr2 (ros2 run jointdep_sim fake_pr2 --ros-args --params-file fake_pr2.yaml).
# Topic, action and service names are parameters so the graph can be pointed at a real robot instead.
fake_pr2:
  ros__parameters:
    world: pr2_cabinet                  # built-in world name or path of a world YAML file
    seed: 0                             # seed of the sensor noise
    joint_states_topic: /joint_states
    wrench_topic: /ft/r_gripper_motor
    wrench_frame: r_wrist_roll_link
    move_action: /fake_pr2/move_joints
    locking_state_service: /fake_pr2/locking_state
    joint_state_rate: 100.0             # [Hz]
    wrench_rate: 1000.0                 # [Hz], at most 1 / time_step
    feedback_rate: 10.0                 # MoveJoints feedback [Hz]
    time_step: 0.001                    # physics step [s]
    physics_period: 0.01                # wall time between physics batches [s]
    force_limit: 40.0                   # arm effort limit on prismatic joints [N]
    torque_limit: 4.0                   # arm effort limit on revolute joints [N m]
    force_noise: 0.05                   # std of each force component [N] (may change while running)
    torque_noise: 0.002                 # std of each torque component [N m]
    force_bias: [0.0, 0.0, 0.0]         # [N]
    torque_bias: [0.0, 0.0, 0.0]        # [N m]
