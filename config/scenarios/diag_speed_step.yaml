# Separating-test / benchmark scenario (issue 13): a short speed step with TOT held by the
# fuel controller -- excites the compressor/turbine maps and the casing heat paths.
name: diag_speed_step
description: "steady at 100 % N_ref, step to 85 % at 20 s, held 70 s; closed loop on TOT_ref"
duration_s: 90.0
fuel_mode: closed_loop
initial:
  kind: steady
  speed_frac: 1.00
profiles:
  n_ref_frac: [[0.0, 1.00], [20.0, 1.00], [20.0, 0.85]]
  tot_ref_frac: [[0.0, 1.0]]
