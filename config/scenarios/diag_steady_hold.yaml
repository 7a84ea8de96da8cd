# Separating-test / benchmark scenario (issue 13): a steady hold at part speed -- the steady
# signature alone (no transient), the reference of "steady or transient".
name: diag_steady_hold
description: "steady hold at 90 % N_ref for 60 s, closed loop on TOT_ref"
duration_s: 60.0
fuel_mode: closed_loop
initial:
  kind: steady
  speed_frac: 0.90
profiles:
  n_ref_frac: [[0.0, 0.90]]
  tot_ref_frac: [[0.0, 1.0]]
