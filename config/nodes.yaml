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
    stale_timeout_s: 0.5       # command age (wall s) that raises a diagnostics ERROR
    duration_s: 0.0            # stop stepping after this simulated time (0: never)
    wait_subscribers: 1        # lockstep: subscribers per truth topic before starting

irb:
  ros__parameters:
    n_ref_rpm: 0.0             # set point before any cmd/n_ref (0: initial speed)

fuel_controller:
  ros__parameters:
    fuel_closed_loop: true     # before any cmd/fuel_closed_loop (no scenario)
    tot_ref_k: 0.0             # before any cmd/tot_ref (0: config design TOT_ref)
    fuel_open_loop_kg_s: 0.0   # before any cmd/fuel_open_loop (0: initial fuel flow)

sensors:
  ros__parameters:
    noise_enabled: true
    seed: 0
