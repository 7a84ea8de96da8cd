# Hot start of the MICRO-10, like the paper's dynamic validation (Fig. 8): the recuperator
# is still hot from a previous run; over 0-150 s the fuel flow is ramped 21 % -> 100 % of
# nominal (open loop, as the paper feeds the measured fuel flow) and N_ref 30 % -> 100 %;
# then held.  Inlet pressure falls and inlet temperature dips slightly as the flow grows.
name: hot_start
description: "Hot restart, fuel 21->100 % and N_ref 30->100 % over 150 s, open-loop fuel (paper Fig. 8)"
duration_s: 400.0
fuel_mode: open_loop
initial:
  kind: hot            # settle fast states at the start point with the recuperator wall held hot
  speed_frac: 0.30
  fuel_frac: 0.21
  recuperator_wall_k: 700.0   # assumed: wall still near its running temperature
# piecewise-linear profiles: [time_s, value] pairs, held after the last point
profiles:
  n_ref_frac: [[0.0, 0.30], [150.0, 1.00]]
  fuel_frac: [[0.0, 0.21], [150.0, 1.00]]
  t_in_k: [[0.0, 288.15], [150.0, 287.65]]      # assumed: intake cools slightly with the flow (Fig. 8 trend)
  p_in_pa: [[0.0, 101250.0], [150.0, 100650.0]]  # assumed: intake filter loss grows with the flow (Fig. 8 trend)
