# oracle_node: serves jointdep/oracle/query in its namespace (ROS 2 parameter file).
oracle_node:
  ros__parameters:
    backend: sim                       # sim: forward to the simulator; human: ask at this terminal; probe: by touch
    sim_service: fake_pr2/locking_state  # relative: resolved in the node's namespace
    timeout: 5.0                       # [s] for the simulator's answer
    joint_states_topic: joint_states   # configuration shown to the person (human backend)
    world: ''                          # world name or file to check requests against ('' = any joint)
    limit_tolerance: 0.05              # [rad or m] joint states this far outside the limits are clipped
    warn_period: 5.0                   # [s] between warnings about rejected inputs of one kind on one topic
    human_p_wrong: 0.02                # probability that a person's answer is wrong (told to the belief)
    move_action: fake_pr2/move_joints  # probe: the MoveJoints server it pushes with
    # probe: calibrated on the Tab. II objects and pr2_cabinet (docs/extensions.md "A probing oracle")
    probe_distance_revolute: 0.02618   # [rad] 1.5 deg, below 2 bins: cpd_node never learns from a probe
    probe_distance_prismatic: 0.008    # [m]
    probe_speed_revolute: 0.2          # [rad/s]
    probe_speed_prismatic: 0.04        # [m/s]
    probe_force_limit_revolute: 2.0    # [N m] a push that has not given stops here: locked
    probe_force_limit_prismatic: 20.0  # [N]
    probe_free_share: 0.5              # share of the distance a free joint gives
    probe_p_wrong_floor: 0.005         # the error rate of a clear probe
    probe_settle_time: 0.3             # [s] still this long before answering
    probe_motion_timeout: 5.0          # [s of ROS time] per push or return
