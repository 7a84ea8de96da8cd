# mgt_twin topic contract: the one place that says which signal travels on which topic,
# in which standard message type and field, in which unit, at which rate, with which
# accuracy (a key into the `sensors` section of the engine config, Table 2 of the paper).
# Read by the rclpy nodes, the bag reader/writer and the validation alike (mgt_twin/contract.py).
schema: mgt_twin/topic-contract/1
namespace: /mgt

# Bench instruments, as logged at 10 Hz (paper Table 2, Fig. 7).  `column` is the plant
# output the signal measures (mgt_twin.model.layout.Y); `accuracy` the relative accuracy key and
# `accuracy_abs` an absolute floor key (thermocouple classes); `lag` = thermocouple lag.
measured:
  compressor_inlet_temperature:  {topic: measured/compressor_inlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T1, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: boundary}
  compressor_inlet_pressure:     {topic: measured/compressor_inlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P1, accuracy: pressure_accuracy, role: boundary}
  compressor_outlet_temperature: {topic: measured/compressor_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T2, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output}
  compressor_outlet_pressure:    {topic: measured/compressor_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P2, accuracy: pressure_accuracy, role: output}
  recuperator_cold_outlet_temperature: {topic: measured/recuperator_cold_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T3, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output}
  recuperator_cold_outlet_pressure:    {topic: measured/recuperator_cold_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P3, accuracy: pressure_accuracy, role: output}
  turbine_inlet_temperature:     {topic: measured/turbine_inlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T4, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output}
  turbine_inlet_pressure:        {topic: measured/turbine_inlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P4, accuracy: pressure_accuracy, role: output}
  turbine_outlet_temperature:    {topic: measured/turbine_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T5, accuracy: tot_accuracy, accuracy_abs: tot_accuracy_abs_k, lag: true, role: output}
  turbine_outlet_pressure:       {topic: measured/turbine_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P5, accuracy: pressure_accuracy, role: output}
  recuperator_hot_outlet_temperature: {topic: measured/recuperator_hot_outlet_temperature, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10, column: T6, accuracy: temperature_accuracy, accuracy_abs: temperature_accuracy_abs_k, lag: true, role: output}
  recuperator_hot_outlet_pressure:    {topic: measured/recuperator_hot_outlet_pressure, type: sensor_msgs/msg/FluidPressure, field: fluid_pressure, unit: Pa, rate_hz: 10, column: P6, accuracy: pressure_accuracy, role: output}
  shaft_speed:                   {topic: measured/shaft_speed, type: sensor_msgs/msg/JointState, field: velocity, unit: rad/s, rate_hz: 10, column: OMEGA, accuracy: speed_accuracy, role: output}
  fuel_mass_flow:                {topic: measured/fuel_mass_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, column: M_F, accuracy: fuel_flow_accuracy, role: input}
  air_mass_flow:                 {topic: measured/air_mass_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, column: M_AIR, accuracy: air_flow_accuracy, role: output}
  electrical_power:              {topic: measured/electrical_power, type: std_msgs/msg/Float64, field: data, unit: W, rate_hz: 10, column: P_EL, accuracy: power_accuracy, role: output}

# Supervisor commands and references (set points of the control desk, Fig. 3).
commands:
  n_ref:           {topic: cmd/n_ref, type: std_msgs/msg/Float64, field: data, unit: rpm, rate_hz: 10}
  tot_ref:         {topic: cmd/tot_ref, type: sensor_msgs/msg/Temperature, field: temperature, unit: degC, rate_hz: 10}
  fuel_mode:       {topic: cmd/fuel_closed_loop, type: std_msgs/msg/Bool, field: data, unit: "true = closed loop on TOT_ref", rate_hz: 10}
  fuel_open_loop:  {topic: cmd/fuel_open_loop, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10}

# Internal loop signals between the nodes.
internal:
  generator_power: {topic: control/generator_power, type: std_msgs/msg/Float64, field: data, unit: W, rate_hz: 100, note: "IRB -> plant, P_el > 0 generating"}
  fuel_command:    {topic: control/fuel_flow, type: std_msgs/msg/Float64, field: data, unit: kg/s, rate_hz: 10, note: "fuel controller -> plant"}
  shaft_speed_irb: {topic: control/shaft_speed, type: sensor_msgs/msg/JointState, field: velocity, unit: rad/s, rate_hz: 100, note: "plant -> IRB at every step (the IRB reads speed directly, like the real one); truth/shaft_speed is the 10 Hz truth sample like every signal's"}
  truth_prefix:    {topic: truth, note: "plant publishes each measured signal's true value under truth/<name> at 10 Hz"}
  diagnostics:     {topic: /diagnostics, type: diagnostic_msgs/msg/DiagnosticArray, unit: "-", rate_hz: 2, note: "plant: on every change of level or fault state, and every diagnostics_period_s (0.5 s wall)"}
