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
      - slave: drawer\n  master: key\n  free_when:\n  - [1.27, 1.62]\ngrasp:\n  joint:
      key\n  position: [0.62, 0.0, 0.8]\n  approach: [1.0, 0.0, 0.0]\n  up: [0.0,
      0.0, 1.0]\n"
  duration:
    nanoseconds: 15949909480
  files:
  - duration:
      nanoseconds: 15949909480
    message_count: 17554
    path: pr2_cabinet_sweep.mcap
    starting_time:
      nanoseconds_since_epoch: 1798143678425426600
  message_count: 17554
  relative_file_paths:
  - pr2_cabinet_sweep.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1798143678425426600
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 15960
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
  - message_count: 1594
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
  version: 9
