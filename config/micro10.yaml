# MITIS MICRO-10 engine parameters for mgt_twin.
# Every number: {value, unit, source, note}. source is one of
#   paper      -- Gaitanis et al., J. Eng. Gas Turbines Power (2026), Table 1/2 or text
#   assumed    -- engineering estimate for a 10 kWe recuperated micro gas turbine (say why)
#   calibrated -- fitted by `mgt-twin calibrate` so the steady state meets Table 1
# SI units inside the model (K, Pa, kg/s, W, J/K, rad/s); rpm only for speeds as the paper quotes them.
schema: mgt_twin/engine-config/1

ambient:
  t_k:   {value: 288.15, unit: K, source: paper, note: "ISO ambient, 15 degC (also T_ref of Eq. 4)"}
  p_pa:  {value: 101325.0, unit: Pa, source: paper, note: "ISO ambient (also p_ref of Eq. 9)"}

reference:
  t_ref_k:  {value: 288.15, unit: K, source: paper, note: "reference temperature of corrected quantities, Eq. 4"}
  p_ref_pa: {value: 101325.0, unit: Pa, source: paper, note: "reference pressure of corrected quantities, Eq. 9"}

composition:
  # dry air, mole fractions
  air_n2:  {value: 0.78084, unit: mol/mol, source: assumed, note: "dry standard air (paper: air is N2, O2, Ar)"}
  air_o2:  {value: 0.20946, unit: mol/mol, source: assumed, note: "dry standard air"}
  air_ar:  {value: 0.00934, unit: mol/mol, source: assumed, note: "dry standard air"}
  air_co2: {value: 0.00036, unit: mol/mol, source: assumed, note: "dry standard air, CO2 kept (inert in Eq. 18)"}
  fuel_ch4:  {value: 0.900, unit: mol/mol, source: paper, note: "natural gas of the bench, Combustion Chamber section"}
  fuel_c2h6: {value: 0.093, unit: mol/mol, source: paper, note: "natural gas of the bench"}
  fuel_co2:  {value: 0.007, unit: mol/mol, source: paper, note: "natural gas of the bench (inert)"}

design:
  speed_rpm: {value: 100000.0, unit: rpm, source: paper, note: "Table 1 nominal rotational speed"}
  p_el_w:    {value: 10000.0, unit: W, source: paper, note: "Table 1 nominal electric power (calibration target)"}
  eta_el:    {value: 0.25, unit: "-", source: paper, note: "Table 1 target electrical efficiency (calibration target)"}
  exhaust_flow_kg_s: {value: 0.160, unit: kg/s, source: paper, note: "Table 1 exhaust mass flow (calibration target)"}
  recuperator_effectiveness: {value: 0.90, unit: "-", source: paper, note: "MITIS target heat recovery 90 %"}

compressor:
  map_file: {value: maps/compressor.yaml, unit: path, source: assumed, note: "public IPC01 radial map scaled to MICRO-10 (see file provenance)"}
  pr_design:   {value: 2.6, unit: "-", source: assumed, note: "cycle pressure ratio at the map design point (recuperated optimum at TIT ~ 930 K)"}
  flow_design_kg_s: {value: 0.159179, unit: kg/s, source: calibrated, note: "corrected air flow at the map design point"}
  eta_design:  {value: 0.77, unit: "-", source: assumed, note: "isentropic efficiency at the map design point, 10 kWe-class centrifugal stage"}
  casing_heat_capacity_j_k: {value: 2500.0, unit: J/K, source: assumed, note: "m_c c_c of Eq. 8: ~5 kg of aluminium housing"}
  g_turbine_to_compressor_w_k: {value: 0.8, unit: W/K, source: assumed, note: "conductance of Q_t-c (Eq. 8), Q = G (T_t,out - T_c,out); ~0.35 kW at nominal"}

turbine:
  map_file: {value: maps/turbine.yaml, unit: path, source: assumed, note: "mean-line radial turbine map (see file provenance)"}
  pr_design:   {value: 2.4, unit: "-", source: assumed, note: "expansion ratio at the map design point (compressor PR less the cycle losses)"}
  flow_design_kg_s: {value: 0.122832, unit: kg/s, source: calibrated, note: "corrected gas flow m sqrt(T/Tref)/(p/pref) at the map design point"}
  eta_design:  {value: 0.83, unit: "-", source: assumed, note: "isentropic efficiency at the map design point, small uncooled radial turbine"}
  tit_design_k: {value: 1050.0, unit: K, source: assumed, note: "inlet temperature at which the map's corrected speed is 1.0"}
  casing_heat_capacity_j_k: {value: 4000.0, unit: J/K, source: assumed, note: "m_t c_t of Eq. 11: ~8 kg of steel volute and shroud"}
  g_loss_w_k: {value: 0.6, unit: W/K, source: assumed, note: "conductance of the ambient part of Q_t,loss (Eq. 11), Q = G (T_t,out - T_amb)"}

recuperator:
  model: {value: bounded, unit: "paper|bounded", source: assumed, note: "bounded = counterflow cells, second-law safe (default); paper = Eqs. 12-13 as written, violations flagged"}
  ua_w_k: {value: 2699.93, unit: W/K, source: calibrated, note: "UA of Eqs. 12-13 (each side), effectiveness 0.90 at nominal"}
  ua_bounded_w_k: {value: 3259.39, unit: W/K, source: calibrated, note: "UA per side of the bounded form, effectiveness 0.90 at nominal"}
  bounded_cells: {value: 12, unit: "-", source: assumed, note: "number of counterflow cells of the bounded form"}
  wall_heat_capacity_j_k: {value: 20000.0, unit: J/K, source: assumed, note: "m_rec c_rec of Eq. 16: ~40 kg of stainless microchannel core"}
  dp_cold_pa_per_kg_s: {value: 55000.0, unit: Pa/(kg/s), source: assumed, note: "Eq. 17 linear cold-side drop, ~2.9 % at nominal (MITIS target < 4 %)"}
  dp_hot_a_pa_per_kg2_s2: {value: 70000.0, unit: Pa/(kg/s)^2, source: assumed, note: "Eq. 17 quadratic hot-side drop, a m^2 term"}
  dp_hot_b_pa_per_kg_s: {value: 6000.0, unit: Pa/(kg/s), source: assumed, note: "Eq. 17 quadratic hot-side drop, b m term; ~3.3 % at nominal"}

combustor:
  heat_capacity_j_k: {value: 3000.0, unit: J/K, source: assumed, note: "m_cc c_cc of Eq. 19: ~6 kg of liner and casing"}
  eta_cc: {value: 0.995, unit: "-", source: paper, note: "combustion efficiency of the MILD burner"}
  t_fuel_k: {value: 303.15, unit: K, source: paper, note: "fuel temperature boundary condition, 30 degC"}
  dp_a: {value: 1.6, unit: "1/(kg/s)^2", source: assumed, note: "Eq. 21 form, relative drop a m_corr^2 (~1.5 % at nominal, MILD combustor)"}
  dp_b: {value: 0.0, unit: "1/(kg/s)", source: assumed, note: "Eq. 21 form, linear term"}

pipes:
  # Eq. 21: p_out = p_in - (a m_corr^2 + b m_corr) p_in; paper: 63 to 1180 Pa, turbine->recuperator largest
  compressor_recuperator_a: {value: 0.040, unit: "1/(kg/s)^2", source: assumed, note: "~280 Pa at nominal"}
  compressor_recuperator_b: {value: 0.0, unit: "1/(kg/s)", source: assumed, note: "linear term"}
  recuperator_combustor_a: {value: 0.060, unit: "1/(kg/s)^2", source: assumed, note: "~400 Pa at nominal (hot air)"}
  recuperator_combustor_b: {value: 0.0, unit: "1/(kg/s)", source: assumed, note: "linear term"}
  turbine_recuperator_a: {value: 0.160, unit: "1/(kg/s)^2", source: assumed, note: "~1180 Pa at nominal, the largest (paper)"}
  turbine_recuperator_b: {value: 0.0, unit: "1/(kg/s)", source: assumed, note: "linear term"}
  exhaust_a: {value: 0.020, unit: "1/(kg/s)^2", source: assumed, note: "stack after the recuperator, ~63 Pa (paper's smallest)"}
  exhaust_b: {value: 0.0, unit: "1/(kg/s)", source: assumed, note: "linear term"}

shaft:
  inertia_kg_m2: {value: 2.0e-4, unit: kg m^2, source: assumed, note: "I of Eq. 20: compressor, turbine and PMSG rotor on one shaft"}
  bearing_loss_nominal_w: {value: 521.031, unit: W, source: calibrated, note: "P_b of Eq. 20 at nominal speed (foil bearings and windage)"}
  bearing_loss_exponent: {value: 2.0, unit: "-", source: assumed, note: "P_b = P_b,nom (N/N_nom)^n, windage-like"}
  eta_generator: {value: 0.99, unit: "-", source: paper, note: "PMSG efficiency"}
  eta_power_electronics: {value: 0.95, unit: "-", source: paper, note: "IRB / inverter conversion efficiency"}
  overspeed_trip_rpm: {value: 115000.0, unit: rpm, source: assumed, note: "ECU overspeed trip (fuel shut off, latched) above 115 % of nominal speed, below the speed sensor's 120 krpm full scale (Table 2); typical of small gas turbines, the MICRO-10's own setting is not published"}
  trip_cooldown_rpm: {value: 30000.0, unit: rpm, source: assumed, note: "after an overspeed trip the generator runs the unfuelled rotor down to this speed and holds it while the hot section cools (a microturbine's cool-down); the hot start's light-off speed, inside the maps"}

irb:
  rate_hz: {value: 100.0, unit: Hz, source: paper, note: "low-frequency speed loop of the IRB"}
  kp_w_per_rad_s: {value: 60.0, unit: W/(rad/s), source: calibrated, note: "speed-loop proportional gain, ensemble grid search on speed_steps; kp dt/(I omega) < 1 down to 30 % speed"}
  ki_w_per_rad: {value: 200.0, unit: W/rad, source: calibrated, note: "speed-loop integral gain, same grid search (overshoot 1 % of a 10 % step)"}
  ramp_rpm_per_s: {value: 5000.0, unit: rpm/s, source: assumed, note: "speed reference slew limit inside the IRB"}
  p_generate_max_w: {value: 20000.0, unit: W, source: assumed, note: "generating limit of the rectifier (2x nominal, short-term)"}
  inertia_estimate_kg_m2: {value: 2.0e-4, unit: kg m^2, source: assumed, note: "IRB's rotor inertia estimate for the acceleration feed-forward (= shaft.inertia_kg_m2)"}
  p_motor_max_w: {value: 6000.0, unit: W, source: assumed, note: "motoring limit of the inverter (start-up)"}

fuel_controller:
  rate_hz: {value: 10.0, unit: Hz, source: assumed, note: "runs on the 10 Hz TOT thermocouple samples"}
  kp_kg_s_per_k: {value: 4.0e-5, unit: kg/s/K, source: calibrated, note: "TOT PI proportional gain, tuned on speed_steps by an ensemble grid search (docs)"}
  ki_kg_s2_per_k: {value: 7.0e-7, unit: kg/s^2/K, source: calibrated, note: "TOT PI integral gain, same grid search"}
  mf_min_kg_s: {value: 2.0e-5, unit: kg/s, source: assumed, note: "lean blow-out guard (~2.5 % of nominal, idle)"}
  mf_max_kg_s: {value: 1.2e-3, unit: kg/s, source: assumed, note: "fuel valve limit (~150 % of nominal)"}
  tot_ref_design_k: {value: 846.492, unit: K, source: calibrated, note: "TOT reference at the nominal point"}
  fuel_nominal_kg_s: {value: 0.00082058, unit: kg/s, source: calibrated, note: "fuel flow of the nominal steady state (scenario fuel is in % of this)"}

sensors:
  # Table 2 accuracies; noise sigma = accuracy * sigma_per_accuracy
  sigma_per_accuracy: {value: 0.5, unit: "-", source: assumed, note: "accuracy class read as a 2-sigma bound"}
  sample_rate_hz: {value: 10.0, unit: Hz, source: paper, note: "bench logging rate"}
  temperature_accuracy: {value: 0.0075, unit: "-", source: paper, note: "Table 2, class 2 type K, inlet/outlet of components"}
  temperature_accuracy_abs_k: {value: 2.5, unit: K, source: paper, note: "class 2 type K: +-2.5 degC or 0.75 %, the larger"}
  tot_accuracy_abs_k: {value: 1.5, unit: K, source: paper, note: "class 1 type K: +-1.5 degC or 0.4 %, the larger"}
  power_accuracy: {value: 0.01, unit: "-", source: assumed, note: "IRB electrical power measurement (not in Table 2)"}
  tot_accuracy: {value: 0.004, unit: "-", source: paper, note: "Table 2, class 1 type K, turbine outlet"}
  pressure_accuracy: {value: 0.002, unit: "-", source: paper, note: "Table 2, 0.2 % (of full scale)"}
  speed_accuracy: {value: 0.005, unit: "-", source: paper, note: "Table 2, controller"}
  fuel_flow_accuracy: {value: 0.015, unit: "-", source: paper, note: "Table 2, 1 % reading + 0.5 % full scale"}
  air_flow_accuracy: {value: 0.03, unit: "-", source: paper, note: "Table 2, Bosch HFM 5"}
  thermocouple_tau_s: {value: 1.5, unit: s, source: assumed, note: "first-order lag of a 3 mm sheathed type K in the gas stream"}

simulation:
  dt_s: {value: 0.01, unit: s, source: paper, note: "plant step = IRB period (100 Hz)"}
  isentropic_method: {value: entropy, unit: "paper|entropy", source: paper, note: "exact, from s0(T) (default: the mean-kappa Eqs. 5-6 under-count compressor and turbine power by 0.2 % and 0.4 %); paper = Eqs. 5-6"}
  matching_tolerance: {value: 1.0e-9, unit: "-", source: assumed, note: "relative mass-flow residual of the compressor-turbine matching"}

# The bench instruments, one per contract channel (msg_defs/topics.yaml).  Accuracy of a
# reading x in the channel's wire unit (degC, Pa, rad/s, kg/s, W):
#   max(pct_reading/100 |x| + pct_full_scale/100 full_scale, floor).
# Bands, the bench emulator's noise (sigma = sensors.sigma_per_accuracy x accuracy) and the
# weights of calibrate and diagnose all follow these declarations.  tau_s: the instrument's
# first-order lag (absent: thermocouples take sensors.thermocouple_tau_s, others none).
instruments:
  compressor_inlet_temperature:  {full_scale: 1200.0, pct_reading: 0.75, pct_full_scale: 0.0, floor: 2.5, unit: degC, source: paper, note: "Table 2, class 2 type K: 2.5 degC or 0.75 %, the larger"}
  compressor_outlet_temperature: {full_scale: 1200.0, pct_reading: 0.75, pct_full_scale: 0.0, floor: 2.5, unit: degC, source: paper, note: "Table 2, class 2 type K"}
  recuperator_cold_outlet_temperature: {full_scale: 1200.0, pct_reading: 0.75, pct_full_scale: 0.0, floor: 2.5, unit: degC, source: paper, note: "Table 2, class 2 type K"}
  turbine_inlet_temperature:     {full_scale: 1200.0, pct_reading: 0.75, pct_full_scale: 0.0, floor: 2.5, unit: degC, source: paper, note: "Table 2, class 2 type K"}
  turbine_outlet_temperature:    {full_scale: 1200.0, pct_reading: 0.4, pct_full_scale: 0.0, floor: 1.5, unit: degC, source: paper, note: "Table 2, class 1 type K: 1.5 degC or 0.4 %, the larger"}
  recuperator_hot_outlet_temperature: {full_scale: 1200.0, pct_reading: 0.75, pct_full_scale: 0.0, floor: 2.5, unit: degC, source: paper, note: "Table 2, class 2 type K"}
  compressor_inlet_pressure:     {full_scale: 160000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; full scale assumed 1.6 bar abs (intake)"}
  compressor_outlet_pressure:    {full_scale: 400000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; full scale assumed 4 bar abs"}
  recuperator_cold_outlet_pressure: {full_scale: 400000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; 4 bar abs"}
  turbine_inlet_pressure:        {full_scale: 400000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; 4 bar abs"}
  turbine_outlet_pressure:       {full_scale: 200000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; 2 bar abs (exhaust side)"}
  recuperator_hot_outlet_pressure: {full_scale: 200000.0, pct_reading: 0.0, pct_full_scale: 0.2, floor: 0.0, unit: Pa, source: assumed, note: "Table 2: 0.2 % of full scale; 2 bar abs"}
  shaft_speed:                   {full_scale: 12566.4, pct_reading: 0.5, pct_full_scale: 0.0, floor: 0.0, unit: rad/s, source: paper, note: "Table 2, 0.5 % (controller); full scale 120 krpm"}
  fuel_mass_flow:                {full_scale: 0.0015, pct_reading: 1.0, pct_full_scale: 0.5, floor: 0.0, unit: kg/s, source: paper, note: "Table 2: 1 % of reading + 0.5 % of full scale; full scale assumed 1.5 g/s (Coriolis)"}
  air_mass_flow:                 {full_scale: 0.28, pct_reading: 3.0, pct_full_scale: 0.0, floor: 0.0, unit: kg/s, source: paper, note: "Table 2, Bosch HFM 5: 3 % of reading; 1000 kg/h range"}
  electrical_power:              {full_scale: 15000.0, pct_reading: 1.0, pct_full_scale: 0.0, floor: 0.0, unit: W, source: assumed, note: "IRB power measurement, 1 % of reading (not in Table 2)"}

# What `mgt-twin calibrate BAG ... --out ENGINE.yaml` may fit (mgt_twin/studies/calibration.py).
# kind scale: theta multiplies the config value (prior 1); kind value: theta is the value.
# excited_by: what a run must contain to determine it (level: any run; speed_range: several
# speeds; transient: a thermal transient).  Bounds are what a 10 kWe-class engine can plausibly be.
calibration:
  compressor_flow:     {target: compressor.flow_design_kg_s, kind: scale, lower: 0.80, upper: 1.25, prior: 1.0, excited_by: level, note: "inducer size: corrected air flow of every speed line (Eq. 4)"}
  compressor_pr:       {target: compressor.pr_design, kind: scale, lower: 0.85, upper: 1.30, prior: 1.0, excited_by: level, note: "impeller loading: PR - 1 of the map (Eq. 4)"}
  compressor_eta:      {target: compressor.eta_design, kind: scale, lower: 0.85, upper: 1.10, prior: 1.0, excited_by: level, note: "stage efficiency level (Eqs. 5-7)"}
  speed_pr_c1:         {target: compressor.speed_pr_c1, kind: value, lower: -0.6, upper: 0.6, prior: 0.0, excited_by: speed_range, note: "speed-line shape: PR - 1 x (1 + c1 (n-1) + c2 (n-1)^2)"}
  speed_pr_c2:         {target: compressor.speed_pr_c2, kind: value, lower: -0.8, upper: 0.8, prior: 0.0, excited_by: speed_range, note: "speed-line shape, quadratic term"}
  speed_flow_c1:       {target: compressor.speed_flow_c1, kind: value, lower: -0.6, upper: 0.6, prior: 0.0, excited_by: speed_range, note: "speed-line shape: flow x (1 + c1 (n-1) + c2 (n-1)^2)"}
  speed_flow_c2:       {target: compressor.speed_flow_c2, kind: value, lower: -0.8, upper: 0.8, prior: 0.0, excited_by: speed_range, note: "speed-line shape, quadratic term"}
  speed_eta_c1:        {target: compressor.speed_eta_c1, kind: value, lower: -0.6, upper: 0.6, prior: 0.0, excited_by: speed_range, note: "efficiency island: eta x (1 + c1 (n-1) + c2 (n-1)^2)"}
  speed_eta_c2:        {target: compressor.speed_eta_c2, kind: value, lower: -0.8, upper: 0.8, prior: 0.0, excited_by: speed_range, note: "efficiency island, quadratic term: how fast efficiency falls away from design speed"}
  turbine_flow:        {target: turbine.flow_design_kg_s, kind: scale, lower: 0.80, upper: 1.25, prior: 1.0, excited_by: level, note: "turbine swallowing capacity (Eq. 9): places the compressor operating point"}
  turbine_eta:         {target: turbine.eta_design, kind: scale, lower: 0.85, upper: 1.10, prior: 1.0, excited_by: level, note: "turbine efficiency level (Eq. 10): power and TOT"}
  recuperator_dp_cold: {target: recuperator.dp_cold_pa_per_kg_s, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: level, note: "air-side pressure loss (Eq. 17): p2 - p3"}
  recuperator_dp_hot:  {target: recuperator.dp_hot_a_pa_per_kg2_s2, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: level, note: "gas-side pressure loss (Eq. 17): p5 - p6"}
  duct_dp:             {target: pipes.turbine_recuperator_a, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: level, note: "turbine -> recuperator duct loss (Eq. 21)"}
  combustor_dp:        {target: combustor.dp_a, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: level, note: "combustor pressure loss (Eq. 21 form): p3 - p4"}
  recuperator_ua:      {target: recuperator.ua_bounded_w_k, kind: scale, lower: 0.6, upper: 1.5, prior: 1.0, excited_by: level, note: "recuperator conductance: effectiveness, T3 and T6 (Eqs. 12-16)"}
  recuperator_ua_exponent: {target: recuperator.ua_flow_exponent, kind: value, lower: -0.3, upper: 1.0, prior: 0.0, excited_by: speed_range, note: "UA x (m_gas / design flow)^n: film coefficients rise with flow (turbulent ~0.6-0.8, laminar microchannels ~0); needs several flows"}
  turbine_heat_loss:   {target: turbine.g_loss_w_k, kind: scale, lower: 0.2, upper: 5.0, prior: 1.0, excited_by: level, note: "turbine casing loss to ambient (Eq. 11)"}
  turbine_to_compressor: {target: compressor.g_turbine_to_compressor_w_k, kind: scale, lower: 0.2, upper: 5.0, prior: 1.0, excited_by: level, note: "conduction turbine -> compressor casing (Eq. 8): T2 above the adiabatic value"}
  compressor_capacity: {target: compressor.casing_heat_capacity_j_k, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: transient, note: "compressor casing heat capacity (Eq. 8): T2 time constant"}
  turbine_capacity:    {target: turbine.casing_heat_capacity_j_k, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: transient, note: "turbine casing heat capacity (Eq. 11): TOT time constant"}
  recuperator_capacity: {target: recuperator.wall_heat_capacity_j_k, kind: scale, lower: 0.3, upper: 3.0, prior: 1.0, excited_by: transient, note: "recuperator wall heat capacity (Eq. 16): the slow drift of T3, T6"}
  bearing_loss:        {target: shaft.bearing_loss_nominal_w, kind: scale, lower: 0.5, upper: 2.0, prior: 1.0, excited_by: level, note: "bearing and windage loss (Eq. 20): electrical power"}
  thermocouple_tau:    {target: sensors.thermocouple_tau_s, kind: value, lower: 0.3, upper: 8.0, prior: 1.5, excited_by: transient, note: "thermocouple first-order lag: phase of every temperature in a transient"}
