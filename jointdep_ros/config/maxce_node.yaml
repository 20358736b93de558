# maxce_node: chooses, moves, asks the oracle, publishes observations (ROS 2 parameter file).
maxce_node:
  ros__parameters:
    world: pr2_cabinet
    strategy: maxce                    # maxce | entropy | random
    objective: kl                      # kl (expected KL) | cross_entropy (literal eq. 1)
    use_changepoints: true             # must match belief_node
    alpha_unlocked: 0.1                # must match belief_node
    alpha_locked: 0.1
    max_actions: 30
    candidates: 4000
    seed: 0
    move_action: /fake_pr2/move_joints # /human_mover/move_joints on a robot without a furniture controller
    joint_states_topic: /joint_states
    max_velocity: 0.0                  # 0: the action server's default speed
    motion_timeout: 60.0               # [s]
    oracle_timeout: 10.0               # [s] per answer; raise it for a human oracle
    oracle_attempts: 3                 # then the step is skipped (no observation)
    server_wait: 60.0                  # [s] for the action server, the oracle and joint states
    belief_wait_warning: 10.0          # [s] waiting for belief_node before a warning
    exit_when_done: true
    initial_sweep: true                # sweep every joint to its upper limit and back before the first action
    source: sim                        # written into every observation
    segments_wait: 3.0                 # [s] after a motion, for its segmentation from cpd_node (0: no wait)
    tick: 0.01                         # [s] state-machine timer
