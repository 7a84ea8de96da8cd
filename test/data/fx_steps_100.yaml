# Speed and fuel steps for the instrument-fault tests (test_effect_library.py): a slow or late channel
# shows on fast changes.  Hot start at 60 % speed, N_ref stepped to 100 % at 10 s with the
# fuel ramped up over 10 s, then down to 80 % / 70 % fuel at 60 s; open-loop fuel.
name: fx_steps_100
description: "Hot start at 60 %, steps to 100 % at 10 s and to 80 % at 60 s, open-loop fuel (fault tests)"
duration_s: 100.0
fuel_mode: open_loop
initial:
  kind: hot
  speed_frac: 0.60
  fuel_frac: 0.45
  recuperator_wall_k: 750.0
profiles:
  n_ref_frac: [[0.0, 0.60], [10.0, 0.60], [10.0, 1.00], [60.0, 1.00], [60.0, 0.80]]
  fuel_frac: [[0.0, 0.45], [10.0, 0.45], [20.0, 1.00], [60.0, 1.00], [62.0, 0.70]]
  t_in_k: [[0.0, 288.15]]
  p_in_pa: [[0.0, 101000.0]]
