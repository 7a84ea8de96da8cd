# Truth engine 2: a second 10 kWe recuperated single-shaft micro gas turbine of the MICRO-10 class,
# simulated by mgt_truth (an engine of its own, not the twin's config/micro10.yaml).
# Every number: {value, unit, source, note}; source one of
#   paper      -- Gaitanis et al., J. Eng. Gas Turbines Power (2026), Table 1/2 or text
#   moose      -- the MOOSE radial map data (mgt_truth/data/moose_radial_maps.yaml)
#   literature -- the reference given in the note
#   assumed    -- engineering estimate for a 10 kWe recuperated micro gas turbine (the note says why)
#   tuned      -- set so that the steady nominal point (100 krpm, TOT loop) meets Table 1
# SI units (K, Pa, kg/s, W, J/K, m^3); rpm for speeds as the paper quotes them.
# Engine 2 is a sister build of engine 1 with a few percent different design point and component
# sizes (a larger recuperator core, a stage placed elsewhere on the map, heavier rotor); every
# difference says "engine 1: ..." in its note.
schema: mgt_truth/engine/1
name: "truth engine 2"

design:
  speed_rpm: {value: 100000.0, unit: rpm, source: paper, note: "Table 1 nominal rotational speed; the compressor map's 90 krpm MOOSE line is scaled onto it"}
  air_flow_kg_s: {value: 0.1656, unit: kg/s, source: tuned, note: "engine 1: 0.1602 (a 3 % larger inducer); corrected compressor flow at the map design point, set for an exhaust flow of ~0.160 kg/s at the nominal point (Table 1); reference flow of every flow-scaled coefficient below"}
  tot_ref_k: {value: 845.0, unit: K, source: tuned, note: "TOT set point of the nominal point (100 krpm, ISO ambient): P_el 10.69 kWe, electrical efficiency 23.9 % (Table 1: 10 kWe, 25 %)"}
  fuel_nominal_kg_s: {value: 9.12e-4, unit: kg/s, source: tuned, note: "fuel flow of the steady nominal point (open-loop fuel schedules are fractions of it)"}
  p_el_rated_w: {value: 10000.0, unit: W, source: paper, note: "Table 1 nominal electric power (inverter rating)"}

intake:
  filter_dp_des_pa: {value: 500.0, unit: Pa, source: assumed, note: "engine 1: 450; panel filter + silencer before the inlet pressure tap, at design flow, ~ m^2 T/p (velocity head); clean filters lose 0.3-1 kPa"}
  duct_dp_des_pa: {value: 150.0, unit: Pa, source: assumed, note: "generator cooling passage between the inlet tap and the compressor face, at design flow, ~ m^2 T/p"}
  generator_ha_des_w_k: {value: 22.0, unit: W/K, source: assumed, note: "generator stator -> intake air film conductance at design flow, ~ m^0.8 (Dittus-Boelter)"}

compressor:
  map_design_flow_raw_kg_s: {value: 0.2440, unit: kg/s, source: moose, note: "engine 1: 0.2495 (further from choke); design point on the MOOSE 90 krpm line (PR 3.228 there, line coordinate x = 0.78: ~7 % pressure-ratio surge margin)"}
  pr_des: {value: 2.86, unit: "-", source: tuned, note: "engine 1: 2.88; map pressure ratio at the design point (face at 288.15 K), in the 2.8-3.2 range of a 10 kWe recuperated stage, set for P_el ~10 kWe at the design TOT"}
  eta_des: {value: 0.770, unit: "-", source: assumed, note: "engine 1: 0.775; peak isentropic efficiency; MOOSE runs this map at 0.79 (0.25 kg/s machine), a 0.16 kg/s stage is ~1.5 points worse (size effect)"}
  eff_speed_coeff: {value: 0.45, unit: "-", source: assumed, note: "efficiency island: eta x (1 - a (n - 1)^2); ~4 points lost at 70 % corrected speed"}
  eff_surge_coeff: {value: 0.30, unit: "-", source: assumed, note: "efficiency island towards surge: 1 - b (x - x_des)^2 (-18 % relative at the surge line)"}
  eff_choke_coeff: {value: 1.20, unit: "-", source: assumed, note: "efficiency island towards choke, steeper (-6 % relative at x = 1)"}
  duct_a_over_l_m: {value: 0.010, unit: m, source: assumed, note: "A/L of the compressor flow path (Greitzer inertance): 0.004 m^2 over 0.4 m"}
  casing_heat_capacity_j_k: {value: 3000.0, unit: J/K, source: assumed, note: "compressor housing and bearing carrier, ~3.3 kg of aluminium"}
  casing_ha_out_des_w_k: {value: 18.0, unit: W/K, source: assumed, note: "housing -> diffuser/volute air at design flow, ~ m^0.8"}
  casing_ha_in_des_w_k: {value: 3.0, unit: W/K, source: assumed, note: "housing -> intake air at the impeller eye at design flow, ~ m^0.8 (diabatic compression)"}
  casing_g_amb_w_k: {value: 0.8, unit: W/K, source: assumed, note: "housing -> test cell, natural convection + radiation of ~0.1 m^2"}

plenums:
  v2_m3: {value: 0.0044, unit: m^3, source: assumed, note: "engine 1: 0.0040; compressor volute, duct and recuperator cold inlet manifold"}
  v3_m3: {value: 0.0045, unit: m^3, source: assumed, note: "engine 1: 0.0040; recuperator cold outlet manifold and duct to the combustor"}
  v4_m3: {value: 0.0030, unit: m^3, source: assumed, note: "combustor (MILD chamber) and turbine scroll"}
  v5_m3: {value: 0.0066, unit: m^3, source: assumed, note: "engine 1: 0.0060; turbine exhaust diffuser, duct and recuperator hot inlet manifold"}

recuperator:
  segments: {value: 36, unit: "-", source: assumed, note: "engine 1: 32; axial segments of the counterflow core (>= 30: effectiveness converged to < 0.1 point)"}
  ha_cold_des_w_k: {value: 2600.0, unit: W/K, source: tuned, note: "engine 1: 2450 (a 6 % larger core); air-side film conductance of the whole core at design flow and 600 K (effectiveness ~0.89 at nominal; MITIS target 0.90)"}
  ha_hot_des_w_k: {value: 2600.0, unit: W/K, source: tuned, note: "engine 1: 2450; gas-side film conductance of the whole core at design flow and 600 K"}
  htc_flow_exponent: {value: 0.8, unit: "-", source: literature, note: "h ~ Re^0.8 Pr^0.4 (Dittus & Boelter 1930; Incropera, Fundamentals of Heat and Mass Transfer, Eq. 8.60)"}
  t_prop_ref_k: {value: 600.0, unit: K, source: assumed, note: "temperature at which the film conductances are stated"}
  wall_heat_capacity_j_k: {value: 18000.0, unit: J/K, source: assumed, note: "engine 1: 16000; core and shell, ~32 kg of stainless steel at 500 J/(kg K)"}
  axial_conductance_w_k: {value: 0.16, unit: W/K, source: assumed, note: "k A / L of the core metal: 16 W/(m K) x 0.005 m^2 / 0.5 m (axial conduction parameter ~1e-3)"}
  shell_conductance_w_k: {value: 0.6, unit: W/K, source: assumed, note: "engine 1: 0.5; shell loss through ~10 cm of mineral wool over ~1 m^2 (k ~ 0.05 W/(m K))"}
  dp_cold_des_pa: {value: 5000.0, unit: Pa, source: assumed, note: "engine 1: 5500; air-side loss at design flow (~1.8 % of p2; MITIS target < 4 % both sides), ~ m^1.75 mu^0.25 / rho (Blasius)"}
  dp_hot_des_pa: {value: 3100.0, unit: Pa, source: assumed, note: "engine 1: 2800; gas-side loss at design flow (~2.7 % of p5), ~ m^1.75 mu^0.25 / rho (Blasius)"}
  dp_flow_exponent: {value: 1.75, unit: "-", source: literature, note: "turbulent friction f = 0.316 Re^-0.25 (Blasius): dp ~ m^1.75"}
  cold_a_over_l_m: {value: 0.020, unit: m, source: assumed, note: "A/L of the air-side flow path (inertance)"}
  hot_a_over_l_m: {value: 0.050, unit: m, source: assumed, note: "A/L of the gas-side flow path and stack (inertance)"}

combustor:
  dp_des_pa: {value: 6000.0, unit: Pa, source: assumed, note: "liner and swirler loss at design flow (~2 % of p3), orifice law dp ~ m^2 / rho"}
  a_over_l_m: {value: 0.020, unit: m, source: assumed, note: "A/L of the combustor flow path (inertance)"}
  eta_cc: {value: 0.997, unit: "-", source: assumed, note: "combustion efficiency of a MILD burner (paper: > 99 %, the twin uses 0.995)"}
  t_fuel_k: {value: 303.15, unit: K, source: paper, note: "fuel temperature boundary condition, 30 degC"}
  liner_heat_capacity_j_k: {value: 1700.0, unit: J/K, source: assumed, note: "engine 1: 1500; liner and inner casing, ~3 kg of Inconel"}
  liner_ha_gas_des_w_k: {value: 40.0, unit: W/K, source: assumed, note: "combustion gas -> liner at design flow, ~ m^0.8"}
  liner_ha_air_des_w_k: {value: 60.0, unit: W/K, source: assumed, note: "liner -> annulus air (regenerative liner cooling) at design flow, ~ m^0.8"}
  liner_g_amb_w_k: {value: 0.6, unit: W/K, source: assumed, note: "combustor casing -> test cell through its lagging"}

turbine:
  flow_capacity: {value: 1.9285e-5, unit: kg K^0.5/(s Pa), source: tuned, note: "m sqrt(T4) / p4 at the collapsed curve's reference (phi = 1), placing the nominal point at the compressor design point"}
  eta_des: {value: 0.830, unit: "-", source: assumed, note: "engine 1: 0.835; peak isentropic efficiency (MOOSE runs its turbine at 0.843; a 10 kWe rotor is slightly worse)"}
  dh_is_des_j_kg: {value: 253050.0, unit: J/kg, source: tuned, note: "isentropic enthalpy drop at the nominal point: U/C0 there is the design (peak-efficiency) blade-speed ratio"}
  t4_des_k: {value: 1032.2, unit: K, source: tuned, note: "turbine inlet temperature of the nominal point (reference of the corrected speed n_t)"}
  speed_flow_coeff: {value: 0.05, unit: "-", source: literature, note: "engine 1: 0.06; flow x (1 - k (n_t^2 - 1)): a radial turbine's flow parameter falls with speed (Watson & Janota 1982, ch. 5: ~5-10 % over the speed range)"}
  casing_heat_capacity_j_k: {value: 5500.0, unit: J/K, source: assumed, note: "engine 1: 5000; scroll, shroud and exhaust diffuser, ~10 kg of cast steel"}
  casing_ha_des_w_k: {value: 30.0, unit: W/K, source: assumed, note: "exhaust gas -> casing at design flow, ~ m^0.8"}
  casing_nc_coeff: {value: 0.11, unit: W/K^1.25, source: literature, note: "engine 1: 0.10; lagged casing to the test cell, Q = C dT^1.25 (laminar natural convection h ~ dT^0.25, McAdams / Holman Table 7-2; C = 1.9 W/(m^2 K^1.25) x 0.05 m^2 equivalent bare area)"}
  g_to_compressor_w_k: {value: 1.1, unit: W/K, source: assumed, note: "engine 1: 1.2; conduction turbine casing -> compressor housing through the bearing carrier and shaft (~0.5 kW at nominal)"}

shaft:
  inertia_kg_m2: {value: 2.4e-4, unit: kg m^2, source: assumed, note: "engine 1: 2.2e-4 (heavier PMSG rotor); compressor, turbine and PMSG rotor on one shaft"}
  friction_des_w: {value: 220.0, unit: W, source: assumed, note: "engine 1: 200; foil-bearing friction at design speed, constant torque (P ~ omega)"}
  windage_des_w: {value: 320.0, unit: W, source: assumed, note: "engine 1: 300; rotor windage at design speed, P ~ omega^exponent"}
  windage_exponent: {value: 2.8, unit: "-", source: literature, note: "windage ~ Cf rho omega^3 r^5, Cf ~ Re^-0.2 (Vrancik, NASA TN D-4849, 1968): omega^2.8"}
  bearing_heat_to_generator: {value: 0.5, unit: "-", source: assumed, note: "fraction of bearing and windage heat carried by the generator's cooling air (rest: housing -> test cell)"}

generator:
  copper_loss_des_w: {value: 190.0, unit: W, source: assumed, note: "engine 1: 170; stator copper loss at the design torque (11 kW shaft power at 100 krpm), ~ torque^2"}
  shaft_power_des_w: {value: 11000.0, unit: W, source: assumed, note: "shaft power at which the copper loss is stated"}
  iron_hysteresis_des_w: {value: 60.0, unit: W, source: literature, note: "core hysteresis loss at design speed, ~ f (Steinmetz; Pyrhonen et al., Design of Rotating Electrical Machines, 2008, ch. 3)"}
  iron_eddy_des_w: {value: 90.0, unit: W, source: literature, note: "core eddy-current loss at design speed, ~ f^2 (same)"}
  heat_capacity_j_k: {value: 4000.0, unit: J/K, source: assumed, note: "stator core and winding, ~8 kg"}
  g_amb_w_k: {value: 1.5, unit: W/K, source: assumed, note: "generator housing -> test cell"}

inverter:
  standby_w: {value: 70.0, unit: W, source: literature, note: "engine 1: 60; no-load loss P0 of the loss model P0 + a P + b P^2/P_rated (Schmidt & Sauer 1996; King et al., Sandia inverter model, SAND2007-5036)"}
  linear_coeff: {value: 0.025, unit: "-", source: assumed, note: "switching and diode losses ~ current"}
  quadratic_coeff: {value: 0.020, unit: "-", source: assumed, note: "resistive losses ~ current^2 (2 % at rated power)"}
  aux_w: {value: 150.0, unit: W, source: assumed, note: "engine 1: 140; ECU, sensors and cooling fans fed from the output (parasitic load)"}

speed_controller:
  kp_w_per_rad_s: {value: 30.0, unit: W/(rad/s), source: assumed, note: "generator-power PI, proportional: closed-loop time constant J omega / kp ~ 0.08 s at design"}
  ki_w_per_rad: {value: 60.0, unit: W/rad, source: assumed, note: "generator-power PI, integral (zero at 2 rad/s)"}
  ramp_rpm_per_s: {value: 3000.0, unit: rpm/s, source: assumed, note: "rate limit of the speed reference inside the IRB"}
  ref_tau_s: {value: 0.2, unit: s, source: assumed, note: "small-signal time constant of the rate-limited reference"}
  p_generate_max_w: {value: 16000.0, unit: W, source: assumed, note: "generating limit of the rectifier (1.6 x rated)"}
  p_motor_max_w: {value: 5000.0, unit: W, source: assumed, note: "motoring limit of the inverter"}
  antiwindup_tau_s: {value: 0.1, unit: s, source: literature, note: "back-calculation tracking time (Astrom & Hagglund, Advanced PID Control, 2006, sec. 3.5)"}

fuel_controller:
  kp_kg_s_per_k: {value: 1.0e-5, unit: kg/(s K), source: assumed, note: "TOT PI, proportional (loop gain ~0.5 with dTOT/dm_f ~ 2.5e5 K/(kg/s))"}
  ki_kg_s2_per_k: {value: 1.5e-6, unit: kg/(s^2 K), source: assumed, note: "TOT PI, integral (integral time ~7 s, well above the 1.5 s thermocouple lag)"}
  mf_min_kg_s: {value: 5.0e-5, unit: kg/s, source: assumed, note: "lean blow-out guard"}
  mf_max_kg_s: {value: 1.6e-3, unit: kg/s, source: assumed, note: "fuel valve limit (~170 % of nominal)"}
  antiwindup_tau_s: {value: 2.0, unit: s, source: literature, note: "back-calculation tracking time (Astrom & Hagglund 2006)"}
  track_tau_s: {value: 1.0, unit: s, source: assumed, note: "open-loop mode: the integrator tracks the fuel command (bumpless transfer)"}
  valve_tau_s: {value: 0.15, unit: s, source: assumed, note: "fuel valve and line, first-order lag"}

sensors:
  thermocouple_tau_s: {value: 1.5, unit: s, source: assumed, note: "first-order lag of a 3 mm sheathed type K at design flow (as the twin's value)"}
  thermocouple_flow_exponent: {value: 0.5, unit: "-", source: literature, note: "tau ~ 1/h ~ (rho v)^-0.5 for a cylinder in cross flow (Hilpert / Churchill-Bernstein, Nu ~ Re^0.5)"}

exhaust:
  stack_dp_des_pa: {value: 300.0, unit: Pa, source: assumed, note: "stack and silencer after the recuperator at design flow, ~ m^2 T/p"}

fuel_booster:
  supply_pa: {value: 102500.0, unit: Pa, source: assumed, note: "low-pressure gas grid, ~12 mbar(g) above the ISO cell (natural gas distribution 20-25 mbar(g) less the line losses)"}
  injection_ratio: {value: 1.25, unit: "-", source: assumed, note: "injection pressure / combustor pressure (injector and control-valve drop)"}
  isothermal_efficiency: {value: 0.45, unit: "-", source: assumed, note: "isothermal efficiency of a small scroll / diaphragm gas booster with after-cooler (the fuel reaches the combustor at t_fuel_k)"}
