rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    jointdep.world: "name: pr2_cabinet\njoints:\n  drawer:\n    type: prismatic\n\
      \    lower: 0.0\n    upper: 0.35\n    position: [0.6, 0.0, 0.75]\n    axis:
      [-1.0, 0.0, 0.0]\n    object: cabinet\n    friction: 5.0\n  key:\n    type:
      revolute\n    lower: 0.0\n    upper: 3.1416\n    position: [0.62, 0.0, 0.8]\n\
      \    axis: [-1.0, 0.0, 0.0]\n    object: cabinet\n    friction: 0.05\n    parent:
      drawer\n    feedback:\n    - {from: 1.27, to: 1.62, friction: 0.3}\nlocks:\n\
      - slave: drawer\n  master: key\n  free_when:\n  - [1.27, 1.62]\n"
  duration:
    nanoseconds: 61812364251
  files:
  - duration:
      nanoseconds: 61812364251
    message_count: 65934
    path: pr2_cabinet_explore.mcap
    starting_time:
      nanoseconds_since_epoch: 1797157867006212424
  message_count: 65934
  relative_file_paths:
  - pr2_cabinet_explore.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1797157867006212424
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 30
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
        RIHS01_2fb87f51a9084bd6b674e5707c4715a3a08d4d3a05b96cc333d5dab5ef1966aa
  - message_count: 32
    topic_metadata:
      name: /jointdep/observations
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
      type: jointdep_msgs/msg/LockingObservation
      type_description_hash: 
        RIHS01_a1c2a902d51ce21580aca186c24be8226626247d3ad2bc98fda442457033fcf1
  - message_count: 59741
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
  - message_count: 5969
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
  - message_count: 65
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
        RIHS01_41f604b97254ac5d0dd1c3cd26df80702a812bc15a8dadc2fac69634a6092fdc
  - message_count: 64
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
  - message_count: 33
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
        RIHS01_60d422e72ec0b6a4d0e64f7d7def0e6a27ca7d6500898a16e984f9fc10a7ab78
  version: 9
