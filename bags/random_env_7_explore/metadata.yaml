rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    jointdep.world: "name: random_7\njoints:\n  door1:\n    type: revolute\n    lower:
      0.0\n    upper: 1.5708\n    position: [0.8, -1.5, 0.9]\n    axis: [0.0, 0.0,
      1.0]\n    object: cupboard_with_lock_1\n    friction: 1.0\n  key1:\n    type:
      revolute\n    lower: 0.0\n    upper: 3.1416\n    position: [0.78, -1.05, 0.95]\n\
      \    axis: [-1.0, 0.0, 0.0]\n    object: cupboard_with_lock_1\n    friction:
      0.05\n    parent: door1\n    feedback:\n    - {from: 0.6769, to: 1.0259, friction:
      0.3}\n  drawer2:\n    type: prismatic\n    lower: 0.0\n    upper: 0.4\n    position:
      [0.8, 0.0, 0.7]\n    axis: [-1.0, 0.0, 0.0]\n    object: drawer_with_handle_2\n\
      \    friction: 5.0\n  handle2:\n    type: revolute\n    lower: 0.0\n    upper:
      1.5708\n    position: [0.78, 0.0, 0.76]\n    axis: [-1.0, 0.0, 0.0]\n    object:
      drawer_with_handle_2\n    friction: 0.1\n    parent: drawer2\n    feedback:\n\
      \    - {from: 1.4573, to: 1.5708, friction: 0.6}\n  drawer3:\n    type: prismatic\n\
      \    lower: 0.0\n    upper: 0.4\n    position: [0.8, 1.2, 0.7]\n    axis: [-1.0,
      0.0, 0.0]\n    object: drawer_with_lock_3\n    friction: 5.0\n  key3:\n    type:
      revolute\n    lower: 0.0\n    upper: 3.1416\n    position: [0.78, 1.3, 0.78]\n\
      \    axis: [-1.0, 0.0, 0.0]\n    object: drawer_with_lock_3\n    friction: 0.05\n\
      \    parent: drawer3\n    feedback:\n    - {from: 2.3742, to: 2.7233, friction:
      0.3}\nlocks:\n- slave: door1\n  master: key1\n  free_when:\n  - [0.6769, 1.0259]\n\
      - slave: drawer2\n  master: handle2\n  free_when:\n  - [1.4573, 1.5708]\n- slave:
      drawer3\n  master: key3\n  free_when:\n  - [2.3742, 2.7233]\n"
  duration:
    nanoseconds: 64489688444
  files:
  - duration:
      nanoseconds: 64489688444
    message_count: 71479
    path: random_env_7_explore.mcap
    starting_time:
      nanoseconds_since_epoch: 1798150995119775201
  message_count: 71479
  relative_file_paths:
  - random_env_7_explore.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798150995119775201
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 2296
    topic_metadata:
      name: /clock
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: best_effort
      serialization_format: cdr
      type: rosgraph_msgs/msg/Clock
      type_description_hash: 
        RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564
  - message_count: 1
    topic_metadata:
      name: /fake_pr2/move_joints/refusals
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/GoalRefusal
      type_description_hash: 
        RIHS01_9a722f486b336115f9d08f263c918e627d2f2a98f25e0843f1d89fc45f1bd4c9
  - message_count: 63950
    topic_metadata:
      name: /ft/r_gripper_motor
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/WrenchStamped
      type_description_hash: 
        RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77
  - message_count: 4801
    topic_metadata:
      name: /joint_states
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 60
    topic_metadata:
      name: /jointdep/action
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/ExplorationAction
      type_description_hash: 
        RIHS01_4912c6a05b50ab99840e398c48c85d12195e4d8e7ecf910181a3a38d42c3ed8f
  - message_count: 37
    topic_metadata:
      name: /jointdep/observations
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: volatile
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/LockingObservation
      type_description_hash: 
        RIHS01_c7ce3d64190baae01e0a57d488b80ac44dd389fd734f840ba84370b30f84434f
  - message_count: 41
    topic_metadata:
      name: /jointdep/segments
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/JointSegmentation
      type_description_hash: 
        RIHS01_db0b4a372f52d1409097453f302bea514fd3130df10138c2d12496b6637833f2
  - message_count: 32
    topic_metadata:
      name: /jointdep/progress
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/ExplorationProgress
      type_description_hash: 
        RIHS01_f9c1e34a6f2b9ed26fc65d97109c8f4bda2c390050427b38f46bf02f6f00f418
  - message_count: 36
    topic_metadata:
      name: /jointdep/segments/latest
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/SegmentBorders
      type_description_hash: 
        RIHS01_b3643deb80c6cf151024aa8efef5196ddcd510e4f1780aec8b891673650e20b0
  - message_count: 79
    topic_metadata:
      name: /jointdep/belief
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/DependencyBelief
      type_description_hash: 
        RIHS01_6a8e2705680959323d23950c6f611177b7ff0d11ce7b4f11ed4233b9b233e88a
  - message_count: 73
    topic_metadata:
      name: /jointdep/belief/latest
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: jointdep_msgs/msg/DependencyBelief
      type_description_hash: 
        RIHS01_6a8e2705680959323d23950c6f611177b7ff0d11ce7b4f11ed4233b9b233e88a
  - message_count: 73
    topic_metadata:
      name: /jointdep/belief_markers
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 854775807
          sec: 9223372036
        depth: 0
        durability: transient_local
        history: unknown
        lifespan:
          nsec: 854775807
          sec: 9223372036
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 854775807
          sec: 9223372036
        reliability: reliable
      serialization_format: cdr
      type: visualization_msgs/msg/MarkerArray
      type_description_hash: 
        RIHS01_86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf
  version: 9
