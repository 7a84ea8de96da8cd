# Short hot start for the effect recording tests (test_effect_library.py): recuperator hot, 10 s held at
# 50 % (compare estimates the start from the first seconds), fuel and N_ref ramped to 100 %
# over 40 s (open loop), then held to 120 s.  Long enough
# for the casings and the heat soak to move, short enough to keep one twin run ~0.1 s.
name: fx_ramp_120
description: "Hot start, 50 % held 10 s, ramp to 100 % over 40 s, held to 120 s (effect recording tests)"
duration_s: 120.0
fuel_mode: open_loop
initial:
  kind: hot
  speed_frac: 0.50
  fuel_frac: 0.40
  recuperator_wall_k: 750.0
profiles:
  n_ref_frac: [[0.0, 0.50], [10.0, 0.50], [50.0, 1.00]]
  fuel_frac: [[0.0, 0.40], [10.0, 0.40], [50.0, 1.00]]
  t_in_k: [[0.0, 288.15]]
  p_in_pa: [[0.0, 101000.0]]
