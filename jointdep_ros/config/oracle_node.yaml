# oracle_node: serves jointdep/oracle/query in its namespace (ROS 2 parameter file).
oracle_node:
  ros__parameters:
    backend: sim                       # sim: forward to the simulator; human: ask at this terminal
    sim_service: fake_pr2/locking_state  # relative: resolved in the node's namespace
    timeout: 5.0                       # [s] for the simulator's answer
    joint_states_topic: joint_states   # configuration shown to the person (human backend)
    world: ''                          # world name or file to check requests against ('' = any joint)
    limit_tolerance: 0.05              # [rad or m] joint states this far outside the limits are clipped
    warn_period: 5.0                   # [s] between warnings about rejected joint states
