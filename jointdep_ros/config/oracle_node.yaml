# oracle_node: serves /jointdep/oracle/query (ROS 2 parameter file).
oracle_node:
  ros__parameters:
    backend: sim                       # sim: forward to the simulator; human: ask at this terminal
    sim_service: /fake_pr2/locking_state
    timeout: 5.0                       # [s] for the simulator's answer
    joint_states_topic: /joint_states  # configuration shown to the person (human backend)
