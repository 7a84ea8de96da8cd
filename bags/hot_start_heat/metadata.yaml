rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    mgt_twin: '{"config": "config/micro10.yaml", "config_sha256": "334e5a98b1f92352fab40d1f0a8267867330d4e12fe9f2683b745c5d9fc66798",
      "effects": ["turbine_compressor_heat:conductance_w_k=2.5"], "generator": "mgt_twin.io.synthetic_bench.bench_record",
      "git_commit": "e645b66e5fe5a1d1a89f31fe8c9a1cbfe650ef1b", "mgt_twin_version":
      "0.1.0", "noise": true, "scenario": "hot_start", "seed": 1}'
  duration:
    nanoseconds: 400000000000
  files:
  - duration:
      nanoseconds: 400000000000
    message_count: 80020
    path: hot_start_heat.mcap
    starting_time:
      nanoseconds_since_epoch: 1704067200000000000
  message_count: 80020
  relative_file_paths:
  - hot_start_heat.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/compressor_inlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/compressor_inlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/compressor_outlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/compressor_outlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/recuperator_cold_outlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/recuperator_cold_outlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/turbine_inlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/turbine_inlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/turbine_outlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/turbine_outlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/recuperator_hot_outlet_temperature
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/recuperator_hot_outlet_pressure
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/FluidPressure
      type_description_hash: 
        RIHS01_22dfb2b145a0bd5a31a1ac3882a1b32148b51d9b2f3bab250290d66f3595bc32
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/shaft_speed
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/fuel_mass_flow
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/air_mass_flow
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 4001
    topic_metadata:
      name: /mgt/measured/electrical_power
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 4001
    topic_metadata:
      name: /mgt/cmd/n_ref
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 4001
    topic_metadata:
      name: /mgt/cmd/tot_ref
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/Temperature
      type_description_hash: 
        RIHS01_72514a14126ab9f8a9abec974c78e5610a367b59db5da355ff1fb982d5bad4b8
  - message_count: 4001
    topic_metadata:
      name: /mgt/cmd/fuel_closed_loop
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Bool
      type_description_hash: 
        RIHS01_feb91e995ff9ebd09c0cb3d2aed18b11077585839fb5db80193b62d74528f6c9
  - message_count: 4001
    topic_metadata:
      name: /mgt/cmd/fuel_open_loop
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  version: 9
