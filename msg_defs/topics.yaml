# mgt_twin topic contract: the one place that says which signal travels on which topic,
# in which standard message type and field, in which unit, at which rate, with which
# accuracy (a key into the `sensors` section of the engine config, Table 2 of the paper).
# Read by the rclpy nodes, the bag reader/writer and the validation alike (mgt_twin/contract.py).
schema: mgt_twin/topic-contract/1
namespace: /mgt

# Bench instruments, as logged at 10 Hz (paper Table 2, Fig. 7).  `column` is the plant
# output the signal measures (mgt_twin.model.layout.Y); `accuracy` the relative accuracy key and
# `accuracy_abs` an absolute floor key (thermocouple classes); `lag` = thermocouple lag.
# `range` = the plausible readings of a MICRO-10 bench in the wire unit (bag reader and
# CSV import refuse a sample outside it).  Wide on purpose -- from a cold engine at -50 degC
# ambient to the material limits: temperatures up to 1230 degC (1500 K, beyond any TIT of an
# uncooled radial turbine, paper: 500-950 degC); pressures 0.5-10 bar absolute (design PR
# 2.6); inlet 0.7-1.1 bar (sea level to ~3000 m); speed up to 16000 rad/s (153 krpm, 1.5x
# the 100 krpm design); fuel up to 10 g/s (12x nominal 0.82 g/s); air up to 0.5 kg/s (3x
# the 160 g/s exhaust flow); power -20..30 kW (motoring at start, 3x the 10 kWe rating).
# The limits are there to catch a wrong unit (bar on a Pa topic is 5 orders low; kelvin on
# a degC topic reads 273 too high on the cooler stations) and garbage (1e30, negative fuel).
measured:
  compressor_inlet_temperature:  {topic: measured/compressor_inlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T1, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: boundary, range: [-50, 60]}
  compressor_inlet_pressure:     {topic: measured/compressor_inlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P1, accuracy: pressure_accuracy, role: boundary, range: [70000, 110000]}
  compressor_outlet_temperature: {topic: measured/compressor_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T2, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output, range: [-50, 380]}
  compressor_outlet_pressure:    {topic: measured/compressor_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P2, accuracy: pressure_accuracy, role: output, range: [50000, 1000000]}
  recuperator_cold_outlet_temperature: {topic: measured/recuperator_cold_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T3, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output, range: [-75, 1230]}
  recuperator_cold_outlet_pressure:    {topic: measured/recuperator_cold_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P3, accuracy: pressure_accuracy, role: output, range: [50000, 1000000]}
  turbine_inlet_temperature:     {topic: measured/turbine_inlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T4, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output, range: [-75, 1230]}
  turbine_inlet_pressure:        {topic: measured/turbine_inlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P4, accuracy: pressure_accuracy, role: output, range: [50000, 1000000]}
  turbine_outlet_temperature:    {topic: measured/turbine_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T5, accuracy: tot_accuracy, accuracy_abs: tot_accuracy_abs_k, lag: true, role: output, range: [-75, 1230]}
  turbine_outlet_pressure:       {topic: measured/turbine_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P5, accuracy: pressure_accuracy, role: output, range: [50000, 1000000]}
  recuperator_hot_outlet_temperature: {topic: measured/recuperator_hot_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T6, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output, range: [-50, 630]}
  recuperator_hot_outlet_pressure:    {topic: measured/recuperator_hot_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P6, accuracy: pressure_accuracy, role: output, range: [50000, 1000000]}
  shaft_speed:                   {topic: measured/shaft_speed, type: sensor_msgs/msg/JointState, field: velocity, unit: rad/s, rate_hz: 10, column: OMEGA, accuracy: speed_accuracy, role: output, range: [0, 16000]}
  fuel_mass_flow:                {topic: measured/fuel_mass_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, column: M_F, accuracy: fuel_flow_accuracy, role: input, range: [0, 0.01]}
  air_mass_flow:                 {topic: measured/air_mass_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, column: M_AIR, accuracy: air_flow_accuracy, role: output, range: [0, 0.5]}
  electrical_power:              {topic: measured/electrical_power, type: std_msgs/msg/Float64, field: data, unit: W, rate_hz: 10, column: P_EL, accuracy: power_accuracy, role: output, range: [-20000, 30000]}

# Supervisor commands and references (set points of the control desk, Fig. 3).
commands:
  n_ref:           {topic: cmd/n_ref, type: std_msgs/msg/Float64, field: data, unit: rpm, rate_hz: 10, range: [0, 153000]}
  tot_ref:         {topic: cmd/tot_ref, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, range: [-75, 1230]}
  fuel_mode:       {topic: cmd/fuel_closed_loop, type: std_msgs/msg/Bool, field: data, unit: "true = closed loop on TOT_ref", rate_hz: 10}
  fuel_open_loop:  {topic: cmd/fuel_open_loop, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, range: [0, 0.01]}

# Internal loop signals between the nodes.
internal:
  generator_power: {topic: control/generator_power, type: sensor_msgs/msg/JointState, field: effort, unit: W, rate_hz: 100, note: "IRB -> plant, P_el > 0 generating (joint generator; effort holds the power in W, not a torque); stamped with the control/shaft_speed sample it answers, so the plant pairs answers with steps by stamp and drops a stale one"}
  fuel_command:    {topic: control/fuel_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, note: "fuel controller -> plant"}
  shaft_speed_irb: {topic: control/shaft_speed, type: sensor_msgs/msg/JointState, field: velocity, unit: rad/s, rate_hz: 100, note: "plant -> IRB at every step (the IRB reads speed directly, like the real one); effort = the generator power (W) the plant applied over the step that ended at this sample, so a lockstep IRB can tell whether its own answer was the one applied; truth/shaft_speed is the 10 Hz truth sample like every signal's"}
  truth_prefix:    {topic: truth, note: "plant publishes each measured signal's true value under truth/<name> at 10 Hz"}
  diagnostics:     {topic: /diagnostics, type: diagnostic_msgs/msg/DiagnosticArray, unit: "-", rate_hz: 2, note: "plant: on every change of level or fault state, and every diagnostics_period_s (0.5 s wall)"}
