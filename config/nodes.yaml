# ROS 2 parameter file of the mgt_twin nodes (python -m mgt_twin.ros.nodes.<node> --ros-args
# --params-file config/nodes.yaml; mgt_twin.ros.launcher passes it to all of them).  Sections
# are /**/<node>: they apply in any namespace (/mgt by default, mgt-twin launch --namespace).  Every
# parameter is declared with a description and range (`ros2 param describe /mgt/plant t_in_k`),
# and the file is checked against them before rclpy reads it: a wrong type, an
# out-of-range value or an unknown name in a node's section ends the node with one line
# naming the parameter.  The values here are the code's defaults (a test checks that);
# docs/nodes.md describes each one.
/**:
  ros__parameters:
    engine_config: ""          # empty: the installed config/micro10.yaml
    scenario: ""               # e.g. hot_start: initial state, boundary and set-point profiles
    initial_speed_frac: 1.0    # steady start at this fraction of design speed (no scenario)
    lockstep: false            # true: plant waits for each step's commands (no sample lost)
    use_sim_time: false        # true: follow /clock (mgt-twin launch --clock-rate R starts a clock node)

/**/plant:
  ros__parameters:
    t_in_k: 288.15             # compressor inlet temperature, K (no scenario)
    p_in_pa: 101325.0          # compressor inlet pressure, Pa (no scenario)
    p_amb_pa: 101325.0         # exhaust discharge pressure, Pa (no scenario)
    stale_timeout_s: 0.25      # generator-power command age (simulated s; lockstep: wall s waiting) -> ERROR;
                               # free-running: the plant's stand-in speed governor holds the speed
    # fuel-loss safe action (free-running): no control/fuel_flow for fuel_timeout_s -> ERROR on
    # /diagnostics and hold the last command for fuel_hold_s, then ramp the fuel down at
    # fuel_ramp_kg_s2 to fuel_min_kg_s (0: fuel_controller.mf_min_kg_s); the next command resumes
    fuel_timeout_s: 0.4        # simulated s (4 missed 10 Hz samples; ERROR <= 0.41 s after the last one)
    fuel_hold_s: 1.0           # simulated s
    fuel_ramp_kg_s2: 1.0e-4    # kg/s per s
    fuel_min_kg_s: 0.0         # kg/s (0: the fuel controller's lower limit)
    diagnostics_period_s: 0.5  # periodic /diagnostics, wall s (changes are published at once)
    late_steps_listed: 100     # newest late steps listed in the late_steps diagnostics value
    duration_s: 0.0            # stop stepping after this simulated time (0: never)
    wait_subscribers: 1        # subscribers per truth topic before the first step (1 = sensor node)
    start_wait_s: 30.0         # free-running: start after this long even if the loop has not answered
    max_catch_up_steps: 10     # free-running: steps one tick may run to catch up missed clock slots
    sim_answer_wait_s: 0.5     # under use_sim_time: wall s a step waits for its answers before holding
    lockstep_fuel_timeout_s: 2.0  # lockstep: wall s without the fuel answer at a sample -> fuel-loss safe action
    lockstep_irb_timeout_s: 2.0   # lockstep: wall s without the IRB answer -> stand-in speed governor
    truth_history_depth: 10000 # samples each truth writer keeps for a subscriber that falls behind (recorders)
    late_tick_ms: 2.0          # free-running: a tick later than this after its slot counts as late

/**/irb:
  ros__parameters:
    n_ref_rpm: 0.0             # set point before any cmd/n_ref (0: initial speed)
    restart_bumpless: true     # started into a running graph: start from the measured electrical power
    restart_settle_s: 0.3      # lockstep restart: wall s for the replayed speed history, then the newest sample
    resume_gap_s: 0.25         # speed samples missing this long (the plant's governor held): re-engage bumpless

/**/fuel_controller:
  ros__parameters:
    fuel_closed_loop: true     # before any cmd/fuel_closed_loop (no scenario)
    tot_ref_k: 0.0             # before any cmd/tot_ref (0: config design TOT_ref)
    fuel_open_loop_kg_s: 0.0   # before any cmd/fuel_open_loop (0: initial fuel flow)
    restart_bumpless: true     # started into a running graph: start from the measured fuel flow
    restart_settle_s: 0.3      # lockstep restart: wall s for the replayed sensor history, then the newest sample
    resume_gap_s: 0.4          # TOT samples missing this long (sensor loop down): re-engage bumpless

/**/sensors:
  ros__parameters:
    noise_enabled: true        # Gaussian instrument noise (Table 2 accuracies)
    seed: 0                    # seed of the per-signal noise streams
    restart_settle_s: 0.3      # lockstep restart: wall s for the replayed truth history, then the newest sample

/**/clock:                       # only with --clock-rate (mgt_twin.ros.nodes.clock_node)
  ros__parameters:
    rate: 5.0                  # simulated s per wall s (ceiling when paced)
    start_s: 0.0               # simulated time the clock starts at
    duration_s: 0.0            # stop advancing after this long (0: never)
    wait_subscribers: 4        # hold the clock until the four nodes subscribe /clock
    max_catch_up_steps: 10     # unpaced: steps one late wall tick may advance
    pace: true                 # advance only when the graph has answered the previous step
    pace_timeout_s: 0.5        # paced: advance anyway after this long (wall s)
