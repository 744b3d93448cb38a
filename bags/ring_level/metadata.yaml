rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 8700000000
  starting_time:
    nanoseconds_since_epoch: 1000010000000
  message_count: 3034
  topics_with_message_count:
  - topic_metadata:
      name: /tti/curve_fit/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/curve_fit/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/curve_fit_hybrid/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/curve_fit_hybrid/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/curve_fit_thesis/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/curve_fit_thesis/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/fusion/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/fusion/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/fusion_presets/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/fusion_presets/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/param_match/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/param_match/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/param_match_presets/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/param_match_presets/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/param_match_thesis/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/param_match_thesis/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/track/confidence
      type: tti_msgs/msg/TtiConfidence
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_c0d51f463c5fc4879671d3f37aca89a6b7d60fc7fdf9f057568c6eae062be36c
    message_count: 67
  - topic_metadata:
      name: /tti/track/estimate
      type: tti_msgs/msg/TtiEstimate
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_a644d0fed2e121cecb8a4aa811e0a64862ace74c01b8f590065ea4a01109d764
    message_count: 67
  - topic_metadata:
      name: /tti/truth
      type: tti_msgs/msg/EngagementTruth
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_bf098fb919381224228bae5c3defaf827c4cc34ebce210b5faffe452ec2803b1
    message_count: 871
  - topic_metadata:
      name: /uv/rings
      type: tti_msgs/msg/RingSums
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_eb0663017c3d615f34add6a10bfd2cf90fe56e04ba59d25bf2ab63aa64229dde
    message_count: 86
  - topic_metadata:
      name: /uv/window
      type: tti_msgs/msg/RingSums
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_eb0663017c3d615f34add6a10bfd2cf90fe56e04ba59d25bf2ab63aa64229dde
    message_count: 871
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - ring_level_0.mcap
  files:
  - path: ring_level_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1000010000000
    duration:
      nanoseconds: 8700000000
    message_count: 3034
  custom_data: null
  ros_distro: jazzy
