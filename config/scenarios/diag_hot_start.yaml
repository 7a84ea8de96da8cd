# Separating-test / benchmark scenario (issue 13): a short hot start -- large temperature
# transients of the recuperator and casings (thermal inertia, heat soak, lags).
name: diag_hot_start
description: "hot restart, fuel 30->90 % and N_ref 50->95 % over 60 s, open-loop fuel, held to 90 s"
duration_s: 90.0
fuel_mode: open_loop
initial:
  kind: hot
  speed_frac: 0.50
  fuel_frac: 0.30
  recuperator_wall_k: 750.0   # assumed: wall still near its running temperature
profiles:
  n_ref_frac: [[0.0, 0.50], [60.0, 0.95]]
  fuel_frac: [[0.0, 0.30], [60.0, 0.90]]
