# Separating-test / benchmark scenario (issue 13): a fuel step at constant speed, made by a
# TOT_ref step of the fuel controller (-5 %): the fuel flow and TIT step, the speed stays.
name: diag_fuel_step
description: "steady at 95 % N_ref, TOT_ref step -5 % at 20 s (the controller steps the fuel), held to 90 s"
duration_s: 90.0
fuel_mode: closed_loop
initial:
  kind: steady
  speed_frac: 0.95
profiles:
  n_ref_frac: [[0.0, 0.95]]
  tot_ref_frac: [[0.0, 1.0], [20.0, 1.0], [20.0, 0.95]]
