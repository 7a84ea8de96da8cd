# ROS 2 parameter file of the mgt_twin nodes (python -m mgt_twin.nodes.<node> --ros-args
# --params-file config/nodes.yaml; mgt_twin.launcher passes it to all four).  Every
# parameter is declared with a description and range: `ros2 param describe /plant t_in_k`.
/**:
  ros__parameters:
    engine_config: ""          # empty: the installed config/micro10.yaml
    scenario: ""               # e.g. hot_start: initial state, boundary and set-point profiles
    initial_speed_frac: 1.0    # steady start at this fraction of design speed (no scenario)
    lockstep: false            # true: plant waits for each step's commands (no sample lost)
    use_sim_time: false

plant:
  ros__parameters:
    t_in_k: 288.15             # compressor inlet temperature, K (no scenario)
    p_in_pa: 101325.0          # compressor inlet pressure, Pa (no scenario)
    p_amb_pa: 101325.0         # exhaust discharge pressure, Pa (no scenario)
    stale_timeout_s: 0.25      # generator-power command age (simulated s; lockstep: wall s waiting) -> ERROR
    # fuel-loss safe action (free-running): no control/fuel_flow for fuel_timeout_s -> ERROR on
    # /diagnostics and hold the last command for fuel_hold_s, then ramp the fuel down at
    # fuel_ramp_kg_s2 to fuel_min_kg_s (0: fuel_controller.mf_min_kg_s); the next command resumes
    fuel_timeout_s: 0.4        # simulated s (4 missed 10 Hz samples; ERROR <= 0.41 s after the last one)
    fuel_hold_s: 1.0           # simulated s
    fuel_ramp_kg_s2: 1.0e-4    # kg/s per s
    fuel_min_kg_s: 0.0         # kg/s (0: the fuel controller's lower limit)
    diagnostics_period_s: 0.5  # periodic /diagnostics, wall s (changes are published at once)
    duration_s: 0.0            # stop stepping after this simulated time (0: never)
    wait_subscribers: 1        # subscribers per truth topic before the first step (1 = sensor node)
    start_wait_s: 30.0         # free-running: start after this long even if the graph is incomplete
    max_catch_up_steps: 10     # free-running: steps one tick may run to catch up missed clock slots
    late_tick_ms: 2.0          # free-running: a tick later than this after its slot counts as late

irb:
  ros__parameters:
    n_ref_rpm: 0.0             # set point before any cmd/n_ref (0: initial speed)

fuel_controller:
  ros__parameters:
    fuel_closed_loop: true     # before any cmd/fuel_closed_loop (no scenario)
    tot_ref_k: 0.0             # before any cmd/tot_ref (0: config design TOT_ref)
    fuel_open_loop_kg_s: 0.0   # before any cmd/fuel_open_loop (0: initial fuel flow)
    restart_bumpless: true     # started into a running graph: start from the measured fuel flow

sensors:
  ros__parameters:
    noise_enabled: true
    seed: 0
