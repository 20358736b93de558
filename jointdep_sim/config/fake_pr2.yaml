# Parameters of fake_pr2 (ros2 run jointdep_sim fake_pr2 --ros-args --params-file fake_pr2.yaml).
# Names are relative (resolved in the node's namespace) and parameters, so the graph can be moved with
# `-r __ns:=/cabinet1` or pointed at a real robot instead.
fake_pr2:
  ros__parameters:
    world: pr2_cabinet                  # built-in world name or path of a world YAML file
    seed: 0                             # seed of the sensor noise
    rate: 1.0                           # simulated seconds per wall second (1: real time); /clock is published
    joint_states_topic: joint_states    # 100 Hz
    wrench_topic: ft/r_gripper_motor    # 1 kHz, published while someone subscribes
    wrench_frame: r_wrist_roll_link
    move_action: fake_pr2/move_joints
    locking_state_service: fake_pr2/locking_state
    state_file: ""                      # JSON file keeping the configuration across restarts ("": none)
    feedback_rate: 10.0                 # MoveJoints feedback [Hz, wall]
    physics_period: 0.01                # wall time between physics batches [s]
    clock_period: 0.02                  # wall time between /clock messages [s]
    force_limit: 40.0                   # arm effort limit on prismatic joints [N]
    torque_limit: 4.0                   # arm effort limit on revolute joints [N m]
    force_noise: 0.05                   # std of each force component [N] (may change while running)
    torque_noise: 0.002                 # std of each torque component [N m]
    force_bias: [0.0, 0.0, 0.0]         # [N]
    torque_bias: [0.0, 0.0, 0.0]        # [N m]
    warn_period: 5.0                    # [s] between warnings about rejected inputs of one kind on one topic
    # robot: pr2 only: the arm controller's path tolerances [rad], as ros2_control's constraints.<joint>.trajectory;
    # a joint further than this off its path aborts the running trajectory and the arm holds
    constraints:
      r_shoulder_pan_joint: {trajectory: 0.002}
      r_shoulder_lift_joint: {trajectory: 0.002}
      r_upper_arm_roll_joint: {trajectory: 0.002}
      r_elbow_flex_joint: {trajectory: 0.002}
      r_forearm_roll_joint: {trajectory: 0.002}
      r_wrist_flex_joint: {trajectory: 0.002}
      r_wrist_roll_joint: {trajectory: 0.02}
