# belief_node: the one owner of the dependency posterior (ROS 2 parameter file; `--params-file` this).
belief_node:
  ros__parameters:
    world: pr2_cabinet                 # built-in world name or world YAML file
    log: ~/.ros/jointdep_observations.jsonl  # observation log (JSON lines), reloaded at start
    use_changepoints: true             # take jointdep/segments (false: constant border probability)
    alpha_unlocked: 0.003              # Dirichlet parameters of a segment (maxce_node reads them from belief_state)
    alpha_locked: 0.003
    marker_frame: world                # frame of /jointdep/belief_markers
    marker_threshold: 0.1              # draw master arrows of at least this probability
    warn_period: 5.0                   # seconds between warnings about rejected inputs of one kind on one topic
    segments_topic: jointdep/segments
    exploration: ""                    # accept only observations of this exploration ("": any)
    max_masters: 2                     # 1: the paper's model (one master or none); 2: pairs of masters too
