"""The truth engine's equations: a lumped-volume (filling and emptying) model of a recuperated
single-shaft micro gas turbine with its controllers, as one ODE system dy/dt = f(t, y).

Stations (contract names in brackets): 0 test cell (T_amb, p_amb); 1 intake after the
filter, where the inlet thermocouple and pressure tap sit [compressor_inlet_*]; face =
compressor face, after the generator cooling passage; 2 compressor outlet plenum
[compressor_outlet_*]; 3 recuperator cold-outlet plenum [recuperator_cold_outlet_*];
4 combustor / turbine-inlet plenum [turbine_inlet_*]; 5 turbine-outlet plenum
[turbine_outlet_*]; 6 exhaust after the core, leak air mixed in [recuperator_hot_outlet_*].

Laws (SI units throughout; T in K, p in Pa, m in kg/s, M in kg, P and Q in W):

* Plenums 2-5 (filling and emptying, the "method of volumes": Fawke & Saravanamuttoo,
  ASME 71-GT-4; Saravanamuttoo et al., Gas Turbine Theory, ch. 9): states gas mass M and
  temperature T, p = M R(z) T / V; mass dM/dt = sum m_in - sum m_out; energy of an ideal
  gas, d(M u)/dt = sum m_in h_in - sum m_out h + Q, i.e.
  M cv dT/dt = sum m_in (h_in - h) + R T (sum m_in - sum m_out) + Q - M (du/dz) dz/dt,
  with absolute enthalpies (Cantera, formation included), so the combustion heat is not a
  source term: it is in h.  Composition z (burnt-fuel mass fraction) of plenums 4 and 5:
  M dz/dt = sum m_in (z_in - z).
* Flow paths between plenums (compressor, recuperator cold side, combustor, recuperator hot
  side + stack) carry momentum: (L/A) dm/dt = p_up - p_down - dp_loss(m) (duct inertance;
  for the compressor the Greitzer model, J. Eng. Power 98 (1976) 190, with the map's
  pressure rise: (L/A) dm/dt = p_face PR(N, m) - p2).  The turbine is a quasi-steady
  nozzle (its map flow at p4/p5), the leak a quasi-steady orifice, m = Cd A sqrt(2 rho dp).
* Recuperator: counterflow, N axial segments, one wall temperature state each; the gas of
  each side is quasi-steady within a segment with the segment's wall temperature, so its
  outlet is T_w + (T_in - T_w) exp(-NTU_i) (exact for a constant wall temperature;
  Incropera, sec. 8.3.3), NTU_i = hA_i / (m cp); the heat to / from the wall is the exact
  enthalpy change m (h_in - h_out) (energy conserved to round-off).  Film conductances
  hA ~ m^0.8 mu^0.2 cp Pr^-0.6 (Dittus-Boelter, Nu = 0.023 Re^0.8 Pr^0.4, properties of air
  at the wall temperature).  Walls: C_i dT_i/dt = Q_hot,i - Q_cold,i + G_ax (T_i-1 - 2 T_i +
  T_i+1) - G_shell,i (T_i - T_amb), adiabatic ends.
* Compressor: map PR and efficiency at corrected speed and flow (``maps.py``); outlet
  enthalpy h_face + (h_is - h_face) / eta (isentropic T from s0, Cantera tables); housing
  node exchanging with the eye air, the volute air, the turbine casing (conduction) and the
  test cell.  Turbine: map flow, efficiency from U/C0, isentropic expansion at z4; casing
  node exchanging with the exhaust gas (NTU form), the compressor housing and the test cell
  (natural convection Q = C dT^1.25 plus any extra conductance).
* Combustor: plenum 4 (gas storage) and a liner node: gas -> liner hA_g (T4 - T_l), liner ->
  annulus air (regenerative cooling, NTU form), liner -> test cell.  Unburnt fuel
  (1 - eta_cc) m_f LHV leaves as chemical energy (an energy sink of plenum 4).
* Shaft (Eq. 20 of the paper in form, terms of its own): J omega domega/dt = P_t - P_c -
  P_friction - P_windage - P_gen, P_friction ~ omega (constant-torque foil bearings),
  P_windage ~ omega^2.8.  Generator: losses copper ~ torque^2, hysteresis ~ omega, eddy
  ~ omega^2 into a stator node, cooled by the intake air (NTU form, hA ~ m^0.8) and the
  housing; inverter P0 + a P + b P^2/P_rated; auxiliaries from the output.
* Controllers (continuous-time states): speed reference rate limiter
  dw_f/dt = R tanh((w_ref - w_f)/(R tau)); generator-power PI u = kp (omega - w_f) + I,
  P_gen = clip(u, -P_motor, P_generate), dI/dt = ki (omega - w_f) + (P_gen - u)/T_aw
  (back-calculation anti-windup, Astrom & Hagglund 2006); TOT PI on the lagged
  thermocouple, m_cmd = clip(kp e + I, m_min, m_max), same anti-windup; open-loop mode
  m_cmd = schedule value, the integrator tracking it (bumpless transfer); fuel valve lag.
* Thermocouples: dT_tc/dt = (T - T_tc)/tau, tau = tau_des (m_des/m)^0.5 (cylinder in
  cross flow, Nu ~ Re^0.5).  The TOT one also feeds the fuel controller.
* Energy quadratures: absolute enthalpy in (air, fuel) and out (exhaust), electric energy,
  every loss to the test cell and the fuel's LHV energy, integrated with the states.

The right-hand side is vectorised: ``y`` may be (n,) or (n, k) (k states at once, as
``solve_ivp(vectorized=True)`` passes them for its finite-difference Jacobian).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .engine import EngineSpec
from .faults import PlantMods
from .maps import compressor_efficiency, compressor_map, turbine_efficiency, turbine_flow
from .thermo import CP0, FILM, H0, MU, GasTables, gas_tables

T_REF_K = 288.15          # reference temperature of corrected quantities, K
P_REF_PA = 101325.0       # reference pressure of corrected quantities, Pa
M_FLOOR = 1e-4            # smallest flow (kg/s) used in a film coefficient / NTU / thermocouple lag
LEAK_CD = 0.6             # discharge coefficient of a crack (sharp-edged orifice)
TC_SIGNALS = ("compressor_inlet_temperature", "compressor_outlet_temperature", "recuperator_cold_outlet_temperature",
              "turbine_inlet_temperature", "turbine_outlet_temperature", "recuperator_hot_outlet_temperature")
SCALAR_STATES = (
    "omega",      # shaft speed, rad/s
    "m_c",        # compressor flow, kg/s
    "M2", "T2",   # plenum 2: gas mass kg, temperature K
    "m_rc",       # recuperator cold-side flow, kg/s
    "M3", "T3",
    "m_cc",       # combustor flow (plenum 3 -> 4), kg/s
    "M4", "T4", "z4",
    "M5", "T5", "z5",
    "m_rh",       # recuperator hot-side flow (plenum 5 -> exhaust), kg/s
    "T_cw",       # compressor housing, K
    "T_tw",       # turbine casing, K
    "T_lin",      # combustor liner, K
    "T_gen",      # generator stator, K
    "w_f",        # rate-limited speed reference, rad/s
    "I_s",        # speed PI integrator, W
    "I_f",        # fuel PI integrator, kg/s
    "m_f",        # fuel flow after the valve, kg/s
    "tc1", "tc2", "tc3", "tc4", "tc5", "tc6",   # thermocouple readings, K
)
QUADRATURES = ("E_in", "E_exh", "E_el", "E_loss", "E_fuel")   # J


class Layout:
    """Indices of the state vector: scalar states, the recuperator walls, the quadratures."""

    def __init__(self, n_seg: int):
        self.n_seg = n_seg
        self.names = list(SCALAR_STATES)
        for k, name in enumerate(SCALAR_STATES):
            setattr(self, name, k)
        self.wall = slice(len(SCALAR_STATES), len(SCALAR_STATES) + n_seg)
        self.n_dyn = len(SCALAR_STATES) + n_seg           # states of the dynamics (no quadratures)
        for k, name in enumerate(QUADRATURES):
            setattr(self, name, self.n_dyn + k)
        self.quad = slice(self.n_dyn, self.n_dyn + len(QUADRATURES))
        self.n = self.n_dyn + len(QUADRATURES)
        self.names += [f"T_w{i}" for i in range(n_seg)] + list(QUADRATURES)


@dataclass
class Inputs:
    """What drives one integration segment: ambient, set points linear in time, fuel mode, faults.

    ``t0``/``t1`` s; ``n_ref_rpm`` / ``tot_ref_k`` / ``fuel_open_kg_s`` (value at t0, value at
    t1); ``closed_loop`` bool; ``mods`` the plant faults' changes; ``thermal_scale`` scales
    every heat capacity (1; smaller only to settle a steady state quickly).
    """

    t0: float
    t1: float
    t_amb_k: float
    p_amb_pa: float
    n_ref_rpm: tuple
    tot_ref_k: tuple
    fuel_open_kg_s: tuple
    closed_loop: bool
    mods: PlantMods
    thermal_scale: float = 1.0
    frozen: np.ndarray | None = None     # bool mask of states held constant (initialisation)

    def at(self, t, pair):
        a, b = pair
        if self.t1 <= self.t0 or a == b:
            return a
        return a + (b - a) * (t - self.t0) / (self.t1 - self.t0)


class TruthModel:
    """The equations of one truth engine (:class:`EngineSpec`) on the Cantera tables and MOOSE maps."""

    def __init__(self, spec: EngineSpec, tables: GasTables | None = None):
        self.spec = spec
        p = spec.p
        self.gas = tables or gas_tables()
        self.lay = Layout(int(p["recuperator.segments"]))
        self.cmap = compressor_map(p["compressor.map_design_flow_raw_kg_s"])
        self.tflow = turbine_flow()
        self.w_des = spec.omega_des
        self.m_des = p["design.air_flow_kg_s"]
        g = self.gas
        # property references of the film-coefficient and friction correlations
        mu, k, pr = g.transport_air(p["recuperator.t_prop_ref_k"])
        cp = g.cp_of(p["recuperator.t_prop_ref_k"])
        self.f_ref = float(mu ** 0.2 * cp * pr ** -0.6)
        self.mu_ref = float(g.transport_air(600.0)[0])
        # design densities of the friction laws: stated at design flow and these densities
        self.rho_c_ref = 3.0e5 / (287.0 * 450.0)           # cold side / combustor inlet air, kg/m^3
        self.rho_cc_ref = 2.9e5 / (287.0 * 800.0)
        self.rho_h_ref = 1.05e5 / (290.0 * 850.0)          # hot side, kg/m^3
        self.rho_0_ref = P_REF_PA / (287.0 * T_REF_K)      # intake, kg/m^3
        self.rho_6_ref = P_REF_PA / (290.0 * 560.0)        # stack
        self.lhv = g.lhv_j_kg
        self.h_fuel = float(g.h_fuel_of(p["combustor.t_fuel_k"]))
        n = self.lay.n_seg
        self.c_seg = p["recuperator.wall_heat_capacity_j_k"] / n
        self.g_ax = p["recuperator.axial_conductance_w_k"] * n          # between neighbouring segments
        self.k_cu = p["generator.copper_loss_des_w"] / (p["generator.shaft_power_des_w"] / self.w_des) ** 2
        self.c_fric = p["shaft.friction_des_w"] / self.w_des
        self.c_wind = p["shaft.windage_des_w"] / self.w_des ** p["shaft.windage_exponent"]

    # ------------------------------------------------------------------ the equations
    def evaluate(self, t: float, y: np.ndarray, u: Inputs, aux: bool = False):
        """dy/dt (same shape as ``y``) and, with ``aux``, a dict of algebraic quantities."""
        one = y.ndim == 1
        Y = y[:, None] if one else y
        p, g, L, fx = self.spec.p, self.gas, self.lay, u.mods
        t_amb, p_amb = u.t_amb_k, u.p_amb_pa
        w = Y[L.omega]
        m_c, m_rc, m_cc, m_rh = Y[L.m_c], Y[L.m_rc], Y[L.m_cc], Y[L.m_rh]
        M2, T2, M3, T3 = Y[L.M2], Y[L.T2], Y[L.M3], Y[L.T3]
        M4, T4, z4, M5, T5, z5 = Y[L.M4], Y[L.T4], Y[L.z4], Y[L.M5], Y[L.T5], Y[L.z5]
        z4 = np.clip(z4, 0.0, g.z_nodes[-1])
        z5 = np.clip(z5, 0.0, g.z_nodes[-1])
        T_cw, T_tw, T_lin, T_gen = Y[L.T_cw], Y[L.T_tw], Y[L.T_lin], Y[L.T_gen]
        Tw = Y[L.wall]
        R_air = g.r[0]
        R4, R5 = g.r_of(z4), g.r_of(z5)
        p2 = M2 * R_air * T2 / p["plenums.v2_m3"]
        p3 = M3 * R_air * T3 / p["plenums.v3_m3"]
        p4 = M4 * R4 * T4 / p["plenums.v4_m3"]
        p5 = M5 * R5 * T5 / p["plenums.v5_m3"]
        mdes = self.m_des
        mcp = np.maximum(m_c, M_FLOOR)
        fl_c = mcp / mdes                                    # relative flows (for the flow-scaled laws)

        # ---- intake: filter (tap after it), generator passage, compressor eye -------------
        h_amb, cp_amb = g.air(t_amb)
        vel_head = fl_c * np.abs(fl_c) * (t_amb / T_REF_K) * (P_REF_PA / p_amb)   # ~ m^2 T / p, 1 at design
        p1 = p_amb - p["intake.filter_dp_des_pa"] * vel_head
        p_face = p1 - (p["intake.duct_dp_des_pa"] + fx.intake_dp_pa) * vel_head
        ntu_gen = p["intake.generator_ha_des_w_k"] * fl_c ** 0.8 / (mcp * cp_amb)
        q_gen_air = (1.0 - np.exp(-ntu_gen)) * mcp * cp_amb * (T_gen - t_amb)
        h_a = h_amb + q_gen_air / mcp
        t_a = t_amb + q_gen_air / (mcp * cp_amb)
        ntu_eye = p["compressor.casing_ha_in_des_w_k"] * fl_c ** 0.8 / (mcp * cp_amb)
        q_eye = (1.0 - np.exp(-ntu_eye)) * mcp * cp_amb * (T_cw - t_a)
        h_face = h_a + q_eye / mcp
        T_face = g.t_from_h(h_face, 0.0, t_a + q_eye / (mcp * cp_amb), steps=1)   # a few K above t_amb

        # ---- compressor ----------------------------------------------------------------
        n_c = (w / self.w_des) * np.sqrt(T_REF_K / T_face)
        phi_c = m_c * np.sqrt(T_face / T_REF_K) / (p_face / P_REF_PA) / mdes / fx.comp_flow
        H, x_c = self.cmap.lookup(n_c, phi_c)
        pr_c = 1.0 + (p["compressor.pr_des"] - 1.0) * H
        eta_c = fx.comp_eta * compressor_efficiency(p["compressor.eta_des"], n_c, x_c, self.cmap.x_des,
                                                    p["compressor.eff_speed_coeff"], p["compressor.eff_surge_coeff"],
                                                    p["compressor.eff_choke_coeff"])
        pr_pos = np.maximum(pr_c, 0.3)
        T2s = g.t_isentropic(T_face, pr_pos, 0.0, steps=2)
        h2s = g.h_of(T2s)
        h2ad = h_face + (h2s - h_face) / eta_c
        P_c = m_c * (h2ad - h_face)
        T2ad = g.t_from_h(h2ad, 0.0, T_face + (T2s - T_face) / eta_c, steps=1)
        cp2 = g.cp_of(T2ad)
        ntu_vol = p["compressor.casing_ha_out_des_w_k"] * fl_c ** 0.8 / (mcp * cp2)
        q_vol = (1.0 - np.exp(-ntu_vol)) * mcp * cp2 * (T_cw - T2ad)
        h2_in = h2ad + q_vol / mcp
        dm_c = p["compressor.duct_a_over_l_m"] * (p_face * pr_c - p2)

        # ---- recuperator ---------------------------------------------------------------
        r2 = g.rows(T2)
        h2, cp2p, mu2 = g.col(r2, H0), g.col(r2, CP0), g.col(r2, MU)
        rho2 = p2 / (R_air * T2)
        dp_rc = p["recuperator.dp_cold_des_pa"] * np.sign(m_rc) * np.abs(m_rc / mdes) ** p["recuperator.dp_flow_exponent"] \
            * (self.rho_c_ref / rho2) * (mu2 / self.mu_ref) ** 0.25
        n_seg = L.n_seg
        rw = g.rows(Tw)
        cp_w_air = g.col(rw, CP0)
        cp_w_hot = g.mix(rw, CP0, z5)
        prop = g.col(rw, FILM) * (1.0 / self.f_ref)
        expn = p["recuperator.htc_flow_exponent"]
        m_rcp = np.maximum(m_rc, M_FLOOR)
        m_rh_p = np.maximum(m_rh, M_FLOOR)
        hA_c = (p["recuperator.ha_cold_des_w_k"] / n_seg) * fx.htc_scale * (m_rcp / mdes) ** expn * prop
        hA_h = (p["recuperator.ha_hot_des_w_k"] / n_seg) * fx.htc_scale * (m_rh_p / mdes) ** expn * prop
        a_c = np.exp(-hA_c / (m_rcp * cp_w_air))        # (N, k)
        a_h = np.exp(-hA_h / (m_rh_p * cp_w_hot))
        Tc = _march(T2, a_c, Tw)                          # (N+1, k) cold temperatures at the segment ends
        Th_rev = _march(T5, a_h[::-1], Tw[::-1])          # hot enters at the far end
        Th = Th_rev[::-1]                                 # Th[i] = hot temperature at boundary i
        hc = g.h_of(Tc)
        hh = g.h_of(Th, z5)
        q_cold = m_rcp * (hc[1:] - hc[:-1])               # heat into the air, per segment
        q_hot = m_rh_p * (hh[1:] - hh[:-1])               # heat out of the gas, per segment
        T3_in, h3_in = Tc[-1], hc[-1]
        # leak from plenum 2 into the exhaust after the core (orifice), and the stack back-pressure p6
        rho6 = p_amb / (R5 * Th[0])
        def stack_p(m):
            fl = m / mdes
            return p_amb + (p["exhaust.stack_dp_des_pa"] + fx.exhaust_dp_pa) * fl * np.abs(fl) * (self.rho_6_ref / rho6)
        p6 = stack_p(m_rh_p)
        if fx.leak_area_m2 > 0.0:
            m_leak = LEAK_CD * fx.leak_area_m2 * np.sqrt(2.0 * rho2 * np.maximum(p2 - p6, 0.0))
            p6 = stack_p(m_rh_p + m_leak)
        else:
            m_leak = 0.0 * p2
        # exhaust: core outlet mixed with the leak air
        m_exh = m_rh_p + m_leak
        h6 = (m_rh_p * hh[0] + m_leak * h2) / m_exh
        z6 = m_rh_p * z5 / m_exh
        T6 = g.t_from_h(h6, z6, Th[0], steps=2)
        g_shell = (p["recuperator.shell_conductance_w_k"] + fx.shell_extra_w_k) / n_seg
        q_shell = g_shell * (Tw - t_amb)
        cond = np.zeros_like(Tw)
        cond[1:] += Tw[:-1] - Tw[1:]
        cond[:-1] += Tw[1:] - Tw[:-1]
        c_seg = self.c_seg * u.thermal_scale
        dTw = (q_hot - q_cold + self.g_ax * cond - q_shell) / c_seg

        # ---- combustor -----------------------------------------------------------------
        h3, cp3 = g.air(T3)
        rho3 = p3 / (R_air * T3)
        dp_cc = p["combustor.dp_des_pa"] * m_cc * np.abs(m_cc) / mdes ** 2 * (self.rho_cc_ref / rho3)
        m_ccp = np.maximum(m_cc, M_FLOOR)
        fl_cc = m_ccp / mdes
        ntu_lin = p["combustor.liner_ha_air_des_w_k"] * fl_cc ** 0.8 / (m_ccp * cp3)
        q_lin_air = (1.0 - np.exp(-ntu_lin)) * m_ccp * cp3 * (T_lin - T3)
        h_cc_in = h3 + q_lin_air / m_ccp
        q_gas_lin = p["combustor.liner_ha_gas_des_w_k"] * fl_cc ** 0.8 * (T4 - T_lin)
        q_lin_amb = p["combustor.liner_g_amb_w_k"] * (T_lin - t_amb)
        m_f = np.maximum(Y[L.m_f], 0.0)
        eta_cc = p["combustor.eta_cc"] * fx.eta_cc
        q_unburnt = (1.0 - eta_cc) * m_f * self.lhv

        # ---- turbine -------------------------------------------------------------------
        pr_t = p4 / p5
        n_t = (w / self.w_des) * np.sqrt(p["turbine.t4_des_k"] / T4)
        phi_t = self.tflow.phi(pr_t) * (1.0 - p["turbine.speed_flow_coeff"] * (n_t * n_t - 1.0))
        m_t = p["turbine.flow_capacity"] * fx.turb_flow * phi_t * p4 / np.sqrt(T4)
        r4 = g.rows(T4)
        h4, cp4 = g.mix(r4, H0, z4), g.mix(r4, CP0, z4)
        du4 = g.col(r4, H0 + 1) - g._rb * T4
        pr_tp = np.maximum(pr_t, 1.0 + 1e-6)
        T5s = g.t_isentropic(T4, 1.0 / pr_tp, z4, steps=2)
        dh_s = h4 - g.h_of(T5s, z4)
        nu_ratio = (w / self.w_des) / np.sqrt(np.maximum(dh_s, 1.0) / p["turbine.dh_is_des_j_kg"])
        eta_t = fx.turb_eta * turbine_efficiency(p["turbine.eta_des"], nu_ratio)
        h5ad = h4 - eta_t * dh_s
        P_t = m_t * (h4 - h5ad)
        m_tp = np.maximum(m_t, M_FLOOR)
        T5ad = g.t_from_h(h5ad, z4, T4 - (T4 - T5s) * eta_t, steps=1)
        cp5 = g.cp_of(T5ad, z4)
        ntu_tc = p["turbine.casing_ha_des_w_k"] * (m_tp / mdes) ** 0.8 / (m_tp * cp5)
        q_gas_tw = (1.0 - np.exp(-ntu_tc)) * m_tp * cp5 * (T5ad - T_tw)
        h5_in = h5ad - q_gas_tw / m_tp
        dT_c = T_tw - t_amb
        q_nc = p["turbine.casing_nc_coeff"] * dT_c * (dT_c * dT_c + 1.0) ** 0.125 + fx.casing_extra_w_k * dT_c
        q_tc = p["turbine.g_to_compressor_w_k"] * (T_tw - T_cw)
        q_cw_amb = p["compressor.casing_g_amb_w_k"] * (T_cw - t_amb)

        # ---- hot-side flow ---------------------------------------------------------------
        r5 = g.rows(T5)
        h5, cp5p, mu5 = g.mix(r5, H0, z5), g.mix(r5, CP0, z5), g.col(r5, MU)
        du5 = g.col(r5, H0 + 1) - g._rb * T5
        rho5 = p5 / (R5 * T5)
        dp_rh = p["recuperator.dp_hot_des_pa"] * np.sign(m_rh) * np.abs(m_rh / mdes) ** p["recuperator.dp_flow_exponent"] \
            * (self.rho_h_ref / rho5) * (mu5 / self.mu_ref) ** 0.25

        # ---- shaft, generator, power electronics, controllers ----------------------------------
        wp = np.maximum(w, 1.0)
        P_fric = fx.friction_scale * self.c_fric * w
        P_wind = fx.windage_scale * self.c_wind * np.abs(w) ** p["shaft.windage_exponent"]
        w_ref = u.at(t, u.n_ref_rpm) * (2.0 * math.pi / 60.0)
        rate = p["speed_controller.ramp_rpm_per_s"] * (2.0 * math.pi / 60.0)
        dw_f = rate * np.tanh((w_ref - Y[L.w_f]) / (rate * p["speed_controller.ref_tau_s"]))
        e_s = w - Y[L.w_f]
        u_s = p["speed_controller.kp_w_per_rad_s"] * e_s + Y[L.I_s]
        P_gen = np.clip(u_s, -p["speed_controller.p_motor_max_w"], p["speed_controller.p_generate_max_w"])
        dI_s = p["speed_controller.ki_w_per_rad"] * e_s + (P_gen - u_s) / p["speed_controller.antiwindup_tau_s"]
        rel_w = w / self.w_des
        L_gen = self.k_cu * (P_gen / wp) ** 2 + p["generator.iron_hysteresis_des_w"] * np.abs(rel_w) \
            + p["generator.iron_eddy_des_w"] * rel_w * rel_w
        P_dc = P_gen - L_gen
        L_inv = p["inverter.standby_w"] + p["inverter.linear_coeff"] * np.abs(P_dc) \
            + p["inverter.quadratic_coeff"] * P_dc * P_dc / p["design.p_el_rated_w"]
        P_ac = P_dc - L_inv
        # fuel gas booster: isothermal compression from the supply to the injection pressure, / efficiency
        p_inj = np.maximum(p["fuel_booster.injection_ratio"] * p4, p["fuel_booster.supply_pa"])
        P_boost = m_f * (g.r_fuel * p["combustor.t_fuel_k"] / p["fuel_booster.isothermal_efficiency"]) \
            * np.log(p_inj / p["fuel_booster.supply_pa"])
        P_el = P_ac - p["inverter.aux_w"] - P_boost
        f_b = p["shaft.bearing_heat_to_generator"]
        q_gen_amb = p["generator.g_amb_w_k"] * (T_gen - t_amb)
        dw = (P_t - P_c - P_fric - P_wind - P_gen) / (p["shaft.inertia_kg_m2"] * wp)

        tot_ref = u.at(t, u.tot_ref_k)
        e_f = tot_ref - Y[L.tc5]
        kp_f = p["fuel_controller.kp_kg_s_per_k"]
        mf_lo, mf_hi = p["fuel_controller.mf_min_kg_s"], p["fuel_controller.mf_max_kg_s"]
        if u.closed_loop:
            u_f = kp_f * e_f + Y[L.I_f]
            m_cmd = np.clip(u_f, mf_lo, mf_hi)
            dI_f = p["fuel_controller.ki_kg_s2_per_k"] * e_f + (m_cmd - u_f) / p["fuel_controller.antiwindup_tau_s"]
        else:
            m_cmd = np.clip(u.at(t, u.fuel_open_kg_s) + 0.0 * e_f, 0.0, mf_hi)
            dI_f = (m_cmd - kp_f * e_f - Y[L.I_f]) / p["fuel_controller.track_tau_s"]
        dm_f = (m_cmd - Y[L.m_f]) / p["fuel_controller.valve_tau_s"]

        # ---- plenum balances --------------------------------------------------------------
        cv2 = cp2p - R_air
        dM2 = m_c - m_rc - m_leak
        dT2 = (np.maximum(m_c, 0.0) * (h2_in - h2) + R_air * T2 * dM2) / (M2 * cv2)
        cv3 = cp3 - R_air
        dM3 = m_rc - m_cc
        dT3 = (np.maximum(m_rc, 0.0) * (h3_in - h3) + R_air * T3 * dM3) / (M3 * cv3)
        cv4 = cp4 - R4
        dM4 = m_cc + m_f - m_t
        dz4 = (m_f * (1.0 - z4) - np.maximum(m_cc, 0.0) * z4) / M4
        dT4 = (np.maximum(m_cc, 0.0) * (h_cc_in - h4) + m_f * (self.h_fuel - h4) + R4 * T4 * dM4
               - q_gas_lin - q_unburnt - M4 * du4 * dz4) / (M4 * cv4)
        cv5 = cp5p - R5
        dM5 = m_t - m_rh
        dz5 = np.maximum(m_t, 0.0) * (z4 - z5) / M5
        dT5 = (np.maximum(m_t, 0.0) * (h5_in - h5) + R5 * T5 * dM5 - M5 * du5 * dz5) / (M5 * cv5)
        dm_rc = p["recuperator.cold_a_over_l_m"] * (p2 - p3 - dp_rc)
        dm_cc = p["combustor.a_over_l_m"] * (p3 - p4 - dp_cc)
        dm_rh = p["recuperator.hot_a_over_l_m"] * (p5 - p6 - dp_rh)

        # ---- walls and casings --------------------------------------------------------------
        ts = u.thermal_scale
        dT_cw = (q_tc - q_eye - q_vol - q_cw_amb) / (p["compressor.casing_heat_capacity_j_k"] * ts)
        dT_tw = (q_gas_tw - q_tc - q_nc) / (p["turbine.casing_heat_capacity_j_k"] * ts)
        dT_lin = (q_gas_lin - q_lin_air - q_lin_amb) / (p["combustor.liner_heat_capacity_j_k"] * ts)
        dT_gen = (L_gen + f_b * (P_fric + P_wind) - q_gen_air - q_gen_amb) / (p["generator.heat_capacity_j_k"] * ts)

        # ---- thermocouples ------------------------------------------------------------------
        tau0, ex = p["sensors.thermocouple_tau_s"], p["sensors.thermocouple_flow_exponent"]
        gas_t = (t_amb + 0.0 * w, T2, T3, T4, T5, T6)
        tc_flow = (mcp, mcp, m_rcp, m_tp, m_tp, m_exh)
        dtc = [(gt - Y[getattr(L, f"tc{j + 1}")]) / (tau0 * np.minimum((mdes / fl) ** ex, 5.0))
               for j, (gt, fl) in enumerate(zip(gas_t, tc_flow))]

        # ---- energy quadratures ---------------------------------------------------------------
        q_loss = (np.sum(q_shell, axis=0) + q_nc + q_cw_amb + q_lin_amb + q_gen_amb + (1.0 - f_b) * (P_fric + P_wind)
                  + L_inv + p["inverter.aux_w"] + P_boost + q_unburnt)
        e_in = m_c * h_amb + m_f * self.h_fuel
        e_exh = m_exh * h6

        d = np.empty_like(Y)
        d[L.omega], d[L.m_c], d[L.M2], d[L.T2], d[L.m_rc] = dw, dm_c, dM2, dT2, dm_rc
        d[L.M3], d[L.T3], d[L.m_cc], d[L.M4], d[L.T4], d[L.z4] = dM3, dT3, dm_cc, dM4, dT4, dz4
        d[L.M5], d[L.T5], d[L.z5], d[L.m_rh] = dM5, dT5, dz5, dm_rh
        d[L.T_cw], d[L.T_tw], d[L.T_lin], d[L.T_gen] = dT_cw, dT_tw, dT_lin, dT_gen
        d[L.w_f], d[L.I_s], d[L.I_f], d[L.m_f] = dw_f, dI_s, dI_f, dm_f
        for j in range(6):
            d[getattr(L, f"tc{j + 1}")] = dtc[j]
        d[L.wall] = dTw
        d[L.E_in], d[L.E_exh], d[L.E_el], d[L.E_loss], d[L.E_fuel] = e_in, e_exh, P_el, q_loss, m_f * self.lhv
        if u.frozen is not None:
            d[u.frozen] = 0.0
        if one:
            d = d[:, 0]
        if not aux:
            return d
        out = {"p1": p1, "p_face": p_face, "T_face": T_face, "p2": p2, "p3": p3, "p4": p4, "p5": p5, "p6": p6,
               "T6": T6, "T3_core": T3_in, "m_exh": m_exh, "m_leak": m_leak, "m_t": m_t, "pr_c": pr_c, "pr_t": pr_t,
               "eta_c": eta_c, "eta_t": eta_t, "n_c": n_c, "x_c": x_c, "phi_c": phi_c, "P_c": P_c, "P_t": P_t,
               "P_gen": P_gen, "P_el": P_el, "P_dc": P_dc, "L_gen": L_gen, "L_inv": L_inv,
               "P_fric": P_fric, "P_wind": P_wind, "P_boost": P_boost, "m_cmd": m_cmd, "tot_ref": tot_ref + 0.0 * w,
               "w_ref": w_ref + 0.0 * w, "q_loss": q_loss, "q_gen_air": q_gen_air, "q_eye": q_eye, "q_vol": q_vol,
               "q_tc": q_tc, "q_nc": q_nc, "q_shell": np.sum(q_shell, axis=0), "q_recup": np.sum(q_cold, axis=0),
               "q_unburnt": q_unburnt, "T_cold_in": T2, "T_hot_in": T5, "T_cold_out": T3_in, "T_hot_out": Th[0],
               "Tw_max": Tw.max(axis=0), "Tw_min": Tw.min(axis=0), "e_in": e_in, "e_exh": e_exh}
        if one:
            out = {k: (v[0] if isinstance(v, np.ndarray) and v.ndim else v) for k, v in out.items()}
        return d, out

    def stored_energy(self, y: np.ndarray) -> np.ndarray:
        """Energy stored in the engine, J (absolute internal energy of the plenum gas, wall and
        casing heat C T, rotor kinetic energy); y (n,) or (n, k)."""
        Y = y[:, None] if y.ndim == 1 else y
        p, g, L = self.spec.p, self.gas, self.lay
        e = 0.0
        for M, T, z in ((Y[L.M2], Y[L.T2], 0.0), (Y[L.M3], Y[L.T3], 0.0), (Y[L.M4], Y[L.T4], Y[L.z4]),
                        (Y[L.M5], Y[L.T5], Y[L.z5])):
            e = e + M * (g.h_of(T, z) - g.r_of(z) * T)
        e = e + self.c_seg * Y[L.wall].sum(axis=0)
        e = e + (p["compressor.casing_heat_capacity_j_k"] * Y[L.T_cw] + p["turbine.casing_heat_capacity_j_k"] * Y[L.T_tw]
                 + p["combustor.liner_heat_capacity_j_k"] * Y[L.T_lin] + p["generator.heat_capacity_j_k"] * Y[L.T_gen])
        e = e + 0.5 * p["shaft.inertia_kg_m2"] * Y[L.omega] ** 2
        return e[0] if y.ndim == 1 else e


def _march(t_in, a, t_wall):
    """Gas temperatures at the N+1 segment boundaries of a stream entering at ``t_in``.

    Over segment i with wall temperature ``t_wall[i]`` the stream's temperature obeys
    T_{i+1} = a_i T_i + (1 - a_i) T_w,i, a_i = exp(-NTU_i); the linear recurrence is solved
    in closed form with cumulative products, all segments at once:
    T_n = P_n (T_0 + sum_{j<n} (1 - a_j) T_w,j / P_{j+1}), P_n = prod_{j<n} a_j.
    """
    P = np.cumprod(a, axis=0)                          # P_{j+1}, j = 0..N-1
    terms = (1.0 - a) * t_wall / P
    out = np.empty((a.shape[0] + 1,) + a.shape[1:])
    out[0] = t_in
    out[1:] = P * (t_in + np.cumsum(terms, axis=0))
    return out
