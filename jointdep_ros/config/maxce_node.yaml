# maxce_node: drives the core Explorer: chooses, moves, asks the oracle, publishes observations (ROS 2 parameter file).
# It keeps no belief of its own: it decides on belief_node's state (jointdep/belief_state).
maxce_node:
  ros__parameters:
    world: pr2_cabinet
    strategy: maxce                    # maxce | entropy | random
    objective: kl                      # kl (expected KL) | cross_entropy (literal eq. 1)
    max_actions: 30
    candidates: 4000
    seed: 0                            # step k draws from (seed, k)
    exploration: ""                    # id written into every observation
    move_action: fake_pr2/move_joints  # human_mover/move_joints on a robot without a furniture controller
    joint_states_topic: joint_states
    max_velocity: 0.0                  # 0: the action server's default speed
    motion_timeout: 60.0               # [s of ROS time] then the goal is cancelled (timed out: no evidence)
    oracle_timeout: 10.0               # [s] per answer; raise it for a human oracle
    oracle_attempts: 3                 # then the step goes on without an answer
    observers: 1                       # subscribers of jointdep/observations to wait for (2 with jointdep explore)
    server_wait: 60.0                  # [s] for the action server, the oracle, belief_node and joint states
    learn_timeout: 300.0               # [s] for cpd_node's borders of a motion
    exit_when_done: true
    initial_sweep: true                # sweep every joint (upper limit, lower limit, back) before the first action
    source: sim                        # written into every observation
    tick: 0.01                         # [s] state-machine timer (wall clock)
    crowding_wait: 30.0                # [s, wall] a second owner of a graph name is seen before the node stops
    warn_period: 5.0                   # [s] between warnings about rejected inputs of one kind on one topic
