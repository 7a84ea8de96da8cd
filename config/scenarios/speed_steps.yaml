# Speed steps with TOT held by the fuel controller, like the paper's Fig. 12: N_ref steps
# lasting minutes, TOT_ref constant at the design value.
name: speed_steps
description: "N_ref steps 100-90-80-90-100 % lasting 3 min, closed loop on TOT_ref (paper Fig. 12)"
duration_s: 780.0
fuel_mode: closed_loop
initial:
  kind: steady         # full steady state at the first N_ref and TOT_ref
  speed_frac: 1.00
profiles:
  n_ref_frac: [[0.0, 1.00], [60.0, 1.00], [60.0, 0.90], [240.0, 0.90], [240.0, 0.80], [420.0, 0.80],
               [420.0, 0.90], [600.0, 0.90], [600.0, 1.00]]
  tot_ref_frac: [[0.0, 1.0]]        # fraction of fuel_controller.tot_ref_design_k
