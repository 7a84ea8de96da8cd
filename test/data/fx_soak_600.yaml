# Load steps for the lag time constants (test_effect_library.py's recording of intake_heat_soak): a
# lag is identifiable only from the response after a step, for several time constants.
# Hot start at 50 %, ramp to 100 % over 20 s, then steps 100 -> 60 -> 100 -> 70 -> 100 %
# every 100 s, each held 2.5 x the 40 s lag.  On the 120 s ramp of the other recording
# tests the heat-soak lag's J minimum scatters 30-74 s over noise seeds for a true 40 s.
name: fx_soak_600
description: "Hot start at 50 %, ramp to 100 %, load steps 100-60-100-70-100 % every 100 s, held to 600 s"
duration_s: 600.0
fuel_mode: open_loop
initial:
  kind: hot
  speed_frac: 0.50
  fuel_frac: 0.40
  recuperator_wall_k: 750.0
profiles:
  n_ref_frac: [[0.0, 0.50], [10.0, 0.50], [30.0, 1.00], [130.0, 1.00], [130.0, 0.60], [230.0, 0.60], [230.0, 1.00],
               [330.0, 1.00], [330.0, 0.70], [430.0, 0.70], [430.0, 1.00]]
  fuel_frac: [[0.0, 0.40], [10.0, 0.40], [30.0, 1.00], [130.0, 1.00], [132.0, 0.50], [230.0, 0.50], [240.0, 1.00],
              [330.0, 1.00], [332.0, 0.62], [430.0, 0.62], [438.0, 1.00]]
  t_in_k: [[0.0, 288.15]]
  p_in_pa: [[0.0, 101000.0]]
