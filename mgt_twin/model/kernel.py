"""The compiled plant kernel: component matching and one time step of the MICRO-10.

Components live in ``components/`` (one per file, each with its paper equations); this
module only connects them in the order of the cycle and integrates the states.

Component matching (the paper's "Component matching" block, Fig. 4) -- method chosen:
**1-D Newton iteration on the compressor beta**, warm-started from the previous step.
For a trial beta the compressor map (Eq. 4) gives pressure ratio and air flow; the cold
side losses (Eqs. 17, 21) and the combustor drop give the turbine inlet pressure; the
hot-side losses walked back from the discharge pressure give the turbine outlet
pressure; the turbine map (Eq. 9) then gives the flow the turbine swallows.  The residual
m_turbine - (m_air + m_fuel) rises monotonically with beta (higher pressure ratio, less
air), so Newton with a bracket on [0, 1] converges in 2-4 steps and an operating point
beyond the surge (beta > 1) or choke (beta < 0) line is reported, not extrapolated.
Why not a plenum volume: a volume small enough to be physical makes the pressure state
stiff (time constant ~ 1 ms) and forces a step far below the IRB's 10 ms; the quasi-
steady matching is what the paper does and keeps the step explicit and cheap.

Time integration: explicit Euler at the IRB period (10 ms).  The fastest thermal state
(the compressor casing) has a time constant of seconds, the shaft under the IRB loop a
few tenths of a second, so the step is well inside the stability limit.
"""
from __future__ import annotations

import math

import numpy as np
from numba import prange

from ..components import combustor, compressor, recuperator, shaft, turbine
from ..components.map_lookup import BETA_HIGH, BETA_LOW, SPEED_HIGH, SPEED_LOW
from ..components.pipe import inlet_pressure_d, outlet_pressure_d
from ..control import fuel as fuel_ctl
from ..control import irb as irb_ctl
from ..thermo import isentropic as isen
from ..thermo.jit import core_jit
from ..thermo.nasa7 import h_scalar, t_from_h_scalar
from . import channels as fx
from . import jitcache  # noqa: F401  (first: the cache of everything below is keyed to the layout)
from .layout import MAX_CELLS, NY, P, S, U, X, Y
from .rows import row

_NEWTON_MAX = 30


@core_jit(inline=True)
def _cycle_residual(p, ctab, cax, ttab, tax, omega, t1, p1, p_amb, t2, t3, t4, t5, t6, m_f, beta):
    """Matching residual at compressor ``beta``: (residual, pr_c, m_a, eta_c, nc, st_c,
    p2, p3, p4, p5, p6, pr_t, m_t, eta_t, beta_t, nt, st_t, d residual / d beta).

    The slope is carried along the chain exactly (forward differentiation: every pressure
    with its d/dbeta, the map slopes of the bilinear cells, the pipe losses of Eq. 21 and
    their inverses by the implicit function), so the Newton step of :func:`match` needs no
    second evaluation of the cycle for a finite difference.
    """
    t_ref = p[P.T_REF]
    p_ref = p[P.P_REF]
    dps = p[P.FX_DP_SCALE]
    pr_c, m_a, eta_c, nc, st_c, dpr_c, dm = compressor.operating_point_d(
        ctab, cax, omega, p[P.OMEGA_NOM], t1, p1, beta, t_ref, p_ref, p[P.C_FLOW_SCALE] * p[P.FX_FLOW_C])
    pr_c, m_a, eta_c = fx.compressor_lines(p, cax, nc, pr_c, m_a, eta_c)   # per-engine calibration (P.CAL_*)
    m_c = m_a - p[P.FX_LEAK_NOW]        # effect channel: the leak bypasses cold side, combustor, turbine
    m_g = m_c + m_f
    m_x = m_a + m_f                     # exhaust pipe: turbine flow + leak
    # every flow moves with m_a: d m_c = d m_g = d m_x = dm
    p2 = p1 * pr_c
    dp2 = p1 * dpr_c
    d = dps * p[P.FX_DP_CR]
    p2a, dp2a = outlet_pressure_d(p2, dp2, t2, m_c, dm, d * p[P.PIPE_CR_A], d * p[P.PIPE_CR_B], t_ref, p_ref)
    k_cold = dps * p[P.FX_DP_REC_C] * p[P.DP_COLD]
    p3 = recuperator.cold_outlet_pressure(p2a, m_c, k_cold)
    dp3 = dp2a - k_cold * dm
    d = dps * p[P.FX_DP_RC]
    p3a, dp3a = outlet_pressure_d(p3, dp3, t3, m_c, dm, d * p[P.PIPE_RC_A], d * p[P.PIPE_RC_B], t_ref, p_ref)
    d = dps * p[P.FX_DP_CC]
    p4, dp4 = outlet_pressure_d(p3a, dp3a, t4, m_g, dm, d * p[P.CC_A], d * p[P.CC_B], t_ref, p_ref)
    d = dps * p[P.FX_DP_EX]
    p6, dp6 = inlet_pressure_d(p_amb, 0.0, t6, m_x, dm, d * p[P.PIPE_EX_A], d * p[P.PIPE_EX_B], t_ref, p_ref)
    d = dps * p[P.FX_DP_REC_H]
    ha = d * p[P.DP_HOT_A]
    hb = d * p[P.DP_HOT_B]
    p5a = recuperator.hot_inlet_pressure(p6, m_g, ha, hb)
    dp5a = dp6 + (2.0 * ha * m_g + hb) * dm
    d = dps * p[P.FX_DP_TR]
    p5, dp5 = inlet_pressure_d(p5a, dp5a, t5, m_g, dm, d * p[P.PIPE_TR_A], d * p[P.PIPE_TR_B], t_ref, p_ref)
    inv_p5 = 1.0 / p5                  # p5 (from the flow alone) is ready before p4
    pr_t = p4 * inv_p5
    dpr_t = (dp4 - pr_t * dp5) * inv_p5
    m_t, eta_t, beta_t, nt, st_t, dmt_dpr, dmt_dp4 = turbine.operating_point_d(
        ttab, tax, omega, p[P.OMEGA_NOM], p[P.T_TIT_DESIGN], t4, p4, pr_t, t_ref, p_ref,
        p[P.T_FLOW_SCALE] * p[P.FX_FLOW_T])
    dm_t = dmt_dpr * dpr_t + dmt_dp4 * dp4
    inv_mg = 1.0 / max(m_g, 1e-6)      # known long before m_t: the division leaves the chain
    res = (m_t - m_g) * inv_mg
    slope = (dm_t - dm) * inv_mg - (res * dm * inv_mg if m_g > 1e-6 else 0.0)
    return (res, pr_c, m_a, eta_c, nc, st_c, p2, p3, p4, p5, p6,
            pr_t, m_t, eta_t, beta_t, nt, st_t, slope)


@core_jit(inline=True)
def match(p, ctab, cax, ttab, tax, omega, t1, p1, p_amb, t2, t3, t4, t5, t6, m_f, beta0):
    """Newton on compressor beta with a [0, 1] bracket: (beta, converged, edge_status, cycle).

    ``cycle`` is the :func:`_cycle_residual` tuple at the returned beta, so the step does
    not evaluate the cycle once more after the matching.  When Newton finds no root inside
    the map, the choke edge (beta 0), then the surge edge (beta 1) are evaluated, and if
    neither is crossed the cycle at the last beta is returned as a failed match.

    One loop with a single call site of :func:`_cycle_residual` (``phase`` says what the
    evaluation is for): the cycle is then inlined once, and the step that inlines this
    function keeps no call that could raise, so numba drops the reference counting of its
    array arguments (``thermo.jit.core_jit``).
    """
    tol = p[P.MATCH_TOL]
    beta = min(max(beta0, 0.0), 1.0)
    lo, hi = 0.0, 1.0
    phase = 0                      # 0 Newton, 1 choke edge, 2 surge edge, 3 the last beta (failed)
    k = 0
    b = beta
    while True:
        cyc = _cycle_residual(p, ctab, cax, ttab, tax, omega, t1, p1, p_amb, t2, t3, t4, t5, t6, m_f, b)
        if phase == 0:
            r = cyc[0]
            if abs(r) < tol:
                return b, True, 0, cyc
            if r > 0.0:
                hi = b
            else:
                lo = b
            slope = cyc[17]                               # exact d residual / d beta of this cell
            nb = b - r / slope if slope > 0.0 else 0.5 * (lo + hi)
            if nb <= lo or nb >= hi:                      # keep inside the bracket (bisection)
                nb = 0.5 * (lo + hi)
            k += 1
            if hi - lo < 1e-12:
                beta = b
            elif k < _NEWTON_MAX:
                b = nb
                continue
            else:
                beta = nb
            phase = 1                                     # no root inside the map: past an edge?
            b = 0.0
        elif phase == 1:
            if cyc[0] > 0.0:
                return 0.0, False, S.C_CHOKE, cyc
            phase = 2
            b = 1.0
        elif phase == 2:
            if cyc[0] < 0.0:
                return 1.0, False, S.C_SURGE, cyc
            phase = 3
            b = beta
        else:
            return beta, False, S.MATCH_FAILED, cyc


@core_jit
def match_beta(p, ctab, cax, ttab, tax, omega, t1, p1, p_amb, t2, t3, t4, t5, t6, m_f, beta0):
    """:func:`match` without the cycle tuple: (beta, converged, edge_status)."""
    beta, ok, edge, _ = match(p, ctab, cax, ttab, tax, omega, t1, p1, p_amb, t2, t3, t4, t5, t6, m_f, beta0)
    return beta, ok, edge


@core_jit(inline=True)
def _beta_start(x):
    """Where the matching's Newton starts: beta extrapolated from the last matched betas.

    The quadratic through the last three (3 b0 - 3 b1 + b2) lands within the matching
    tolerance in most steps, so the first cycle evaluation already converges and the
    Newton step -- the second evaluation of :func:`_cycle_residual` -- is skipped (hot start:
    86 % of steps, speed steps 55 %; from the last beta alone: < 0.1 % and 8 %).  The answer
    is the same root to within that tolerance.  With less history (a start state,
    ``X.BETA_HIST`` = 0, or after a failed match): linear, then the last beta.
    """
    b0 = x[X.BETA_C]
    hist = x[X.BETA_HIST]
    if hist >= 2.0:
        return 3.0 * (b0 - x[X.BETA_C1]) + x[X.BETA_C2]
    if hist >= 1.0:
        return 2.0 * b0 - x[X.BETA_C1]
    return b0


@core_jit(inline=True)
def _power_meter(x, p, p_el):
    """Record P_el as the bench's power meter does: the mean over its sample period.

    Returns the reading for the step starting now -- the mean of the per-step P_el over the
    last *complete* sample period [t_j - T_s, t_j), which at a sample instant t_j is the
    period just ended -- then adds this step's P_el (held over the step, so the mean of the
    steps is the exact time mean).  One 10 ms value would alias the IRB's 100 Hz dynamics
    into the 10 Hz record (``test/test_energy_audit.py``).  The period starts with the first step
    of a start state (PEL_COUNT = 0), which both the batch run and the live plant node
    make the first step of a sample; before a complete period the reading is this step's
    P_el.  State in the appended columns X.PEL_*, so batch and live record the same.
    """
    reading = x[X.PEL_MEAN] if x[X.PEL_HAVE] != 0.0 else p_el
    x[X.PEL_SUM] += p_el
    x[X.PEL_COUNT] += 1.0
    if x[X.PEL_COUNT] >= int(p[P.SAMPLE_DT] / p[P.DT] + 0.5):
        x[X.PEL_MEAN] = x[X.PEL_SUM] / x[X.PEL_COUNT]
        x[X.PEL_SUM] = 0.0
        x[X.PEL_COUNT] = 0.0
        x[X.PEL_HAVE] = 1.0
    return reading


@core_jit(inline=True)
def _wall_capacity(p) -> float:
    """The recuperator wall's heat capacity (Eq. 16), with the thermal scale and its effect channel."""
    return p[P.THERMAL_SCALE] * p[P.C_WALL] * p[P.FX_CAP_W]


@core_jit(inline=True)
def rec_inputs(p, y):
    """The recuperator's stream inputs of this step, from what :func:`step_front` wrote into ``y``:
    (m_cold, T_cold,in, m_hot, T_hot,in, UA).  The cold flow is the air less the leak (effect
    channel), the UA moves with the gas flow (``P.CAL_UA_FLOW_EXP``).  One function for the scalar step and
    the lanes of :func:`run`, so both hand the recuperator the same numbers."""
    m_c = y[Y.M_AIR] - y[Y.M_LEAK]
    m_g = y[Y.M_GAS]
    ua = p[P.UA] * p[P.FX_UA] * fx.ua_flow_factor(p, m_g)
    return m_c, y[Y.T2], m_g, y[Y.T5], ua


@core_jit(inline=True)
def step_front(x, p, c_air, c_nu, r_air, ctab, cax, ttab, tax, t1, p1, p_amb, m_f, y, c_gas):
    """The part of :func:`plant_step` before the recuperator: effect channels, matching and
    compressor (Eqs. 4-8, 17, 21).

    Writes what the rest of the step needs into ``y`` (its outputs so far: flows, pressures,
    the maps' operating points) and the products' coefficients into ``c_gas``, integrates
    the compressor casing and keeps the matching's memory.  Returns status bits.  The
    recuperator needs only these, and the step's other parts do not need the recuperator
    before :func:`step_back`, so the ensemble (:func:`run`) steps the recuperators of a
    block of engines together in between.

    Three parts: :func:`front_match`, the compressor's isentropic outlet (Eqs. 5-7) and
    :func:`front_finish`; :func:`run` takes the outlets of a block's engines side by side
    (``isentropic.entropy_lanes``) between the other two.
    """
    status, t1e = front_match(x, p, c_air, c_nu, ctab, cax, ttab, tax, t1, p1, p_amb, m_f, y, c_gas)
    h2ss, h_in, t_is = compressor.outlet(c_air, r_air, t1e, y[Y.PR_C], y[Y.ETA_C], int(p[P.ISEN_METHOD]),
                                         x[X.T_IS_C])
    return status | front_finish(x, p, c_air, y, h2ss, h_in, t_is)


@core_jit(inline=True)
def front_match(x, p, c_air, c_nu, ctab, cax, ttab, tax, t1, p1, p_amb, m_f, y, c_gas):
    """:func:`step_front` up to the compressor's outlet: effect channels, matching, the
    products' coefficients, the outputs so far and the matching's memory.  Returns (status
    bits, T_in of the compressor as the effect channels leave it)."""
    omega = x[X.OMEGA]
    t2 = x[X.T_C_OUT]
    t4 = x[X.T_CC_OUT]
    t5 = x[X.T_T_OUT]
    t3 = x[X.T_REC_C_OUT]
    t6 = x[X.T_REC_H_OUT]
    scale = p[P.THERMAL_SCALE]
    status = 0

    # effect channels (mgt_twin.model.channels): heat sites, ramp, leak, intake/exhaust losses
    fx.begin_step(p, x)
    fx.heat_sites(p, x, p[P.T_AMB], t1, t2, t3, t4, t5, t6, scale, y)
    q_gen = fx.inlet_heat(p, x)
    # heat reaching the compressor inlet flow (diabatic compression, heat soak, generator heat)
    q_inlet = p[P.FX_G_INLET] * (t5 - t1) + y[Y.Q_HX_INLET] + q_gen
    m_prev = max(x[X.M_AIR], 1e-3)
    t1e = t_from_h_scalar(c_air, h_scalar(c_air, t1) + q_inlet / m_prev, t1) if q_inlet != 0.0 else t1
    p1e = fx.intake_pressure(p, x, t1, p1, y)
    p_ex = fx.exhaust_pressure(p, x, m_f, p_amb, y)

    beta, ok, edge, cyc = match(p, ctab, cax, ttab, tax, omega, t1e, p1e, p_ex, t2, t3, t4, t5, t6, m_f,
                                _beta_start(x))
    status |= edge
    (res, pr_c, m_a, eta_c, nc, st_c, p2, p3, p4, p5, p6, pr_t, m_t, eta_t, beta_t, nt, st_t, _) = cyc
    if st_c & SPEED_LOW:
        status |= S.C_SPEED_LOW
    if st_c & SPEED_HIGH:
        status |= S.C_SPEED_HIGH
    if st_t & SPEED_LOW:
        status |= S.T_SPEED_LOW
    if st_t & SPEED_HIGH:
        status |= S.T_SPEED_HIGH
    if st_t & BETA_HIGH:
        status |= S.T_BETA_HIGH
    if st_t & BETA_LOW:
        status |= S.T_BETA_LOW
    eta_c *= p[P.FX_ETA_C]
    eta_t *= p[P.FX_ETA_T]
    m_l = p[P.FX_LEAK_NOW]
    m_c = m_a - m_l
    m_g = m_c + m_f
    far = m_f / m_c
    combustor.products_coeffs(c_air, c_nu, far, c_gas)

    # outputs at t_k (the compressor's power and casing in front_finish; the recuperator's, the
    # combustor's, the turbine's and the shaft's in step_back)
    y[Y.OMEGA] = omega
    y[Y.SPEED_RPM] = omega * 60.0 / (2.0 * math.pi)
    y[Y.T1] = t1; y[Y.P1] = p1; y[Y.T2] = t2; y[Y.P2] = p2; y[Y.P3] = p3
    y[Y.T4] = t4; y[Y.P4] = p4; y[Y.T5] = t5; y[Y.P5] = p5; y[Y.P6] = p6
    y[Y.M_AIR] = m_a; y[Y.M_GAS] = m_g; y[Y.M_F] = m_f; y[Y.FAR] = far
    y[Y.PR_C] = pr_c; y[Y.BETA_C] = beta; y[Y.NC_NORM] = nc; y[Y.ETA_C] = eta_c
    y[Y.PR_T] = pr_t; y[Y.BETA_T] = beta_t; y[Y.NT_NORM] = nt; y[Y.ETA_T] = eta_t
    y[Y.T_WALL] = x[X.T_W0]
    y[Y.MATCH_RESIDUAL] = res; y[Y.Q_INLET] = q_inlet
    y[Y.Q_GEN_INLET] = q_gen; y[Y.M_LEAK] = m_l

    # keep the memories of this step
    if ok:                                   # the predictor's history (a failed match restarts it)
        x[X.BETA_C2] = x[X.BETA_C1]
        x[X.BETA_C1] = x[X.BETA_C]
        x[X.BETA_HIST] = min(x[X.BETA_HIST] + 1.0, 2.0)
        # remembered: the accepted beta refined by its own Newton step (free: r and the slope
        # are in hand).  A predictor accepted within the tolerance would otherwise be carried
        # on while the residual drifts up to it, a 1e-9 sawtooth in the flows at rest.
        x[X.BETA_C] = min(max(beta - res / cyc[17], 0.0), 1.0) if cyc[17] > 0.0 else beta
    else:
        x[X.BETA_HIST] = 0.0
        x[X.BETA_C] = beta
    x[X.M_AIR] = m_a
    return status, t1e


@core_jit(inline=True)
def front_finish(x, p, c_air, y, h2ss, h_in, t_is):
    """:func:`step_front` after the compressor's outlet (``h2ss``, ``h_in`` = h(T_in), ``t_is``,
    Eqs. 5-7): its power, the casing (Eq. 8) integrated.  Returns status bits."""
    x[X.T_IS_C] = t_is                       # the next step's Newton starts here
    w_c = h2ss - h_in                        # specific work, Eq. (7)
    m_a = y[Y.M_AIR]
    t2 = y[Y.T2]
    p_c = m_a * w_c
    q_tc = p[P.G_TC] * (y[Y.T5] - t2) + p[P.FX_Q_C] + fx.node_heat(p, y, fx.SITE_C_CASING)
    dt2 = compressor.casing_rate(c_air, m_a, h2ss, t2, q_tc, p[P.THERMAL_SCALE] * p[P.C_CASING] * p[P.FX_CAP_C])
    y[Y.P_C] = p_c
    y[Y.Q_TC] = q_tc
    y[Y.DT2] = dt2
    x[X.T_C_OUT] = t2 + p[P.DT] * dt2        # explicit Euler
    # A division by zero gives inf / NaN here, never an exception (thermo/jit.py: none can
    # leave the prange of `run`).  A NaN or infinity of this step reaches every rate and the
    # matching, so their sum tells (here and in step_back); the state is left as it is, the
    # bit says so.
    if not math.isfinite(dt2 + m_a + y[Y.BETA_C]):
        return S.NONFINITE
    return 0


@core_jit(inline=True)
def step_back(x, p, c_air, c_nu, r_air, r_nu, p_el, y, c_gas, dtw, t3n, t6n, q_c, q_rl, crossed):
    """The part of :func:`plant_step` after the recuperator: its outputs, the combustor (Eq. 19),
    the turbine (Eqs. 9-11), the shaft (Eq. 20), the leak's mixing and the wall (Eq. 16).

    ``t3n`` .. ``crossed`` and ``dtw`` are the recuperator's answer for the inputs
    :func:`rec_inputs` gave it; ``p_el`` the step's power command, as :func:`step_front` had
    it.  The rest comes from what step_front wrote into ``y`` and ``c_gas``.  Returns
    status bits.

    Three parts, as :func:`step_front`: :func:`back_start`, the turbine's isentropic outlet
    (Eqs. 5, 6, 10) and :func:`back_finish`."""
    status, r_gas = back_start(p, c_air, r_air, r_nu, c_gas, y, dtw, t3n, crossed)
    h5ss, h_in, t_is = turbine.outlet(c_gas, r_gas, y[Y.T4], y[Y.PR_T], y[Y.ETA_T], int(p[P.ISEN_METHOD]),
                                      x[X.T_IS_T])
    return status | back_finish(x, p, c_air, c_nu, p_el, y, c_gas, dtw, t3n, t6n, q_c, q_rl, h5ss, h_in, t_is)


@core_jit(inline=True)
def back_start(p, c_air, r_air, r_nu, c_gas, y, dtw, t3n, crossed):
    """:func:`step_back` up to the turbine's outlet: the wall's effect heat, the combustor's
    rate (Eq. 19, into ``y[Y.DT4]``).  Returns (status bits, the products' gas constant)."""
    status = 0
    m_c = y[Y.M_AIR] - y[Y.M_LEAK]
    far = y[Y.FAR]
    fx.wall_heat(p, y, dtw, _wall_capacity(p))
    if crossed:
        status |= S.REC_SECOND_LAW
    cap_cc = p[P.THERMAL_SCALE] * p[P.C_CC] * p[P.FX_CAP_CC]
    y[Y.DT4] = combustor.outlet_rate(c_air, c_gas, m_c, t3n, y[Y.M_F], p[P.H_FUEL], p[P.LHV],
                                     p[P.ETA_CC] * p[P.FX_ETA_CC], y[Y.T4], cap_cc) + fx.node_heat(
                                         p, y, fx.SITE_COMBUSTOR) / cap_cc
    return status, (r_air + far * r_nu) / (1.0 + far)


@core_jit(inline=True)
def back_finish(x, p, c_air, c_nu, p_el, y, c_gas, dtw, t3n, t6n, q_c, q_rl, h5ss, h_in, t_is):
    """:func:`step_back` after the turbine's outlet (``h5ss``, ``h_in`` = h(T_in), ``t_is``):
    the turbine casing (Eq. 11), the shaft (Eq. 20), the leak's mixing, the outputs and the
    integration.  Returns status bits."""
    dt = p[P.DT]
    status = 0
    x[X.T_IS_T] = t_is
    w_t = h_in - h5ss                        # specific work, Eq. (10)
    omega = y[Y.OMEGA]
    m_a = y[Y.M_AIR]
    m_l = y[Y.M_LEAK]
    m_g = y[Y.M_GAS]
    m_f = y[Y.M_F]
    t1 = y[Y.T1]
    t2 = y[Y.T2]
    t4 = y[Y.T4]
    t5 = y[Y.T5]
    p_c = y[Y.P_C]
    dt4 = y[Y.DT4]

    # turbine, Eqs. (9)-(11); Q_t,loss = ambient loss + conduction to the compressor + the heat
    # the diabatic-compression channel takes into the intake air - effect heat into the casing
    p_t = m_g * w_t
    q_amb = p[P.G_T_LOSS] * (t5 - p[P.T_AMB])
    q_tloss = q_amb + p[P.G_TC] * (t5 - t2) + p[P.FX_G_INLET] * (t5 - t1) - fx.node_heat(p, y, fx.SITE_T_CASING)
    dt5 = turbine.casing_rate(c_gas, m_g, h5ss, t5, q_tloss, p[P.THERMAL_SCALE] * p[P.T_CASING] * p[P.FX_CAP_T])

    # shaft, Eq. (20)
    p_b = shaft.bearing_loss(omega, p[P.OMEGA_NOM], p[P.P_BEARING_NOM] * p[P.FX_BEARING], p[P.BEARING_EXP])
    if p[P.SPEED_HELD] != 0.0:
        p_el = shaft.balancing_power(p_t, p_c, p_b, p[P.ETA_GEN], p[P.ETA_PE])
    p_pe = shaft.conversion_loss(p_el, p[P.ETA_GEN], p[P.ETA_PE])
    domega = shaft.speed_rate(omega, p[P.INERTIA], p_t, p_c, p_b, p_pe, p_el)
    p_el_meter = _power_meter(x, p, p_el)

    # leak: mixes into the exhaust before the T6 thermocouple; next step's leak from this step's pressures
    m_l_next = fx.leak_flow(p, y[Y.P2], y[Y.P6])
    if m_l != 0.0:
        t6n = fx.mix_leak(c_air, c_nu, m_a, m_f, m_g, t6n, m_l, t2, c_gas)

    y[Y.T3] = t3n; y[Y.T6] = t6n; y[Y.Q_REC] = q_c
    y[Y.P_T] = p_t; y[Y.P_B] = p_b; y[Y.P_PE] = p_pe; y[Y.P_EL] = p_el_meter
    y[Y.P_EL_INST] = p_el
    y[Y.Q_T_LOSS] = q_amb
    y[Y.EPS_REC] = (t3n - t2) / (t5 - t2) if abs(t5 - t2) > 1e-9 else 0.0
    y[Y.Q_REC_LOSS] = q_rl
    y[Y.DT4] = dt4; y[Y.DT5] = dt5; y[Y.DOMEGA] = domega
    y[Y.DTW] = dtw[0]

    if p[P.SPEED_HELD] == 0.0:
        x[X.OMEGA] = max(omega + dt * domega, 1.0)
    x[X.T_CC_OUT] = t4 + dt * dt4
    x[X.T_T_OUT] = t5 + dt * dt5
    if p[P.WALL_FROZEN] == 0.0:
        n = int(p[P.N_CELLS]) if int(p[P.REC_MODEL]) == recuperator.BOUNDED else 1
        for k in range(n):
            x[X.T_W0 + k] += dt * dtw[k]
    x[X.T_REC_C_OUT] = t3n
    x[X.T_REC_H_OUT] = t6n
    fx.end_step(p, x, m_l_next, p_pe)
    if not math.isfinite(domega + dt4 + dt5 + dtw[0] + p_el):
        status |= S.NONFINITE
    return status


@core_jit
def plant_step(x, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, t1, p1, p_amb, p_el, m_f, y, c_gas, dtw):
    """Advance one engine by dt with commands (p_el, m_f); write its outputs into ``y``.

    ``y`` receives the algebraic outputs at the *start* of the step (time t_k) and the
    state derivatives; ``x`` is advanced to t_k + dt.  ``c_gas`` (2, 7) and ``dtw``
    (MAX_CELLS,) are scratch arrays so the step allocates nothing.  Returns status bits.

    :func:`step_front`, the recuperator (Eqs. 12-17) and :func:`step_back`: the same three
    parts :func:`run` takes for a block of engines, there with the recuperators side by side.
    """
    status = step_front(x, p, c_air, c_nu, r_air, ctab, cax, ttab, tax, t1, p1, p_amb, m_f, y, c_gas)
    m_c, t2, m_g, t5, ua = rec_inputs(p, y)
    t3n, t6n, q_c, q_h, q_rl, crossed = recuperator.step(
        int(p[P.REC_MODEL]), c_air, m_c, t2, c_gas, m_g, t5, x[X.T_W0:], int(p[P.N_CELLS]), ua,
        p[P.FX_G_REC_LOSS], p[P.T_AMB], _wall_capacity(p), dtw, x[X.REC_E_C0:], MAX_CELLS)
    return status | step_back(x, p, c_air, c_nu, r_air, r_nu, p_el, y, c_gas, dtw, t3n, t6n, q_c, q_rl, crossed)


@core_jit
def control_tick(x, p, u_row, tot_true: float, sample: bool):
    """Controllers and the TOT thermocouple for one plant step: returns (p_el, m_f, status).

    The IRB runs every step (100 Hz) on shaft speed, after its reference shaper turns the
    10 Hz N_ref staircase into a ramp (control/irb.py: no feed-forward kicks); the
    thermocouple lag and the fuel controller run at the sample instants (10 Hz) on the
    measured TOT, as on the bench.
    """
    status = 0
    if sample:
        a = 1.0 - math.exp(-p[P.SAMPLE_DT] / p[P.TC_TAU]) if p[P.TC_TAU] > 0.0 else 1.0
        x[X.TOT_MEAS] += a * (tot_true - x[X.TOT_MEAS])
        tot_meas = x[X.TOT_MEAS] + u_row[U.TOT_NOISE]
        m_f, x[X.FUEL_INT], lim = fuel_ctl.update(
            x[X.FUEL_INT], tot_meas, u_row[U.TOT_REF], int(u_row[U.FUEL_MODE]), u_row[U.M_F_OPEN],
            p[P.FUEL_KP], p[P.FUEL_KI], p[P.FUEL_MIN], p[P.FUEL_MAX], p[P.SAMPLE_DT])
        x[X.M_F] = m_f
        if lim:
            status |= S.FUEL_LIMIT
    x[X.NREF_SAMPLE], x[X.NREF_SHAPED], x[X.NREF_RATE] = irb_ctl.shape_reference(
        x[X.NREF_STARTED] != 0.0, x[X.NREF_SAMPLE], x[X.NREF_SHAPED], x[X.NREF_RATE], x[X.IRB_REF],
        u_row[U.N_REF_RPM], p[P.SAMPLE_DT], p[P.DT])
    x[X.NREF_STARTED] = 1.0
    p_el, x[X.IRB_INT], x[X.IRB_REF], lim = irb_ctl.update(
        x[X.IRB_INT], x[X.IRB_REF], x[X.OMEGA], x[X.NREF_SHAPED], p[P.IRB_KP], p[P.IRB_KI],
        p[P.IRB_RAMP], p[P.IRB_PMAX], p[P.IRB_PMOTOR], p[P.DT], p[P.IRB_JFF])
    x[X.P_EL] = p_el
    if lim:
        status |= S.IRB_LIMIT
    return p_el, x[X.M_F], status


# Engines per block of `run`: the lanes of the recuperator's vectorised cell loop.
LANES = recuperator.LANES


@core_jit(inline=True)
def _record(out, e, j, y, x, uj, n_y, t):
    """The outputs of engine ``e`` at sample ``j`` (the step that starts at the sample instant)."""
    for i in range(n_y):
        out[e, j, i] = y[i]
    out[e, j, Y.TIME] = t
    out[e, j, Y.TOT_MEAS] = x[X.TOT_MEAS] + uj[U.TOT_NOISE]
    out[e, j, Y.N_REF_RPM] = uj[U.N_REF_RPM]
    out[e, j, Y.TOT_REF] = uj[U.TOT_REF]


@core_jit(parallel=True)
def run(x, p, c_air, c_nu, r_air, r_nu, ctab, cax, ttab, tax, u, steps_per_sample, t0, out, n_threads):
    """Closed-loop simulation of an ensemble over the input rows ``u`` (one per sample).

    ``x`` (n, NX) and ``p`` (n, NP) have the ensemble axis first; ``out`` (n, len(u), NY)
    receives the outputs at each sample instant.  Returns the OR of all status bits per
    engine.  Engines are independent: they are cut into blocks of up to ``LANES`` (at least
    one block per thread of the ``n_threads`` numba runs ``prange`` on, where there are
    engines enough), and the blocks are spread over the cores.

    Within a block every engine takes each step together: controllers and
    :func:`step_front` one engine after the other, then the recuperators of all of them
    side by side (``recuperator.step_lanes``: the cell loop vectorises across engines), then
    :func:`step_back`.  The isentropic outlets inside the two halves are taken side by side
    too (``isentropic.entropy_lanes``, where every engine of the block has the exact
    method): their Newtons on T(s°) are serial chains, and a block's chains fill the core's
    idle cycles.  That is :func:`plant_step` reordered between independent engines,
    with the same arithmetic, so every engine's run is bit for bit the run it has alone
    (n = 1, a block of one, takes :func:`plant_step` itself) and the live plant node's
    (``test/test_lanes.py``).  A block whose engines differ in recuperator form or
    cell count steps each engine by :func:`plant_step`.  During the run the cells' memory of
    a lane block lives in ``mem`` (lanes innermost) and is written back to ``x`` at the end.

    Why one function of this length: it is the ``prange`` body and what the block's engines
    share inside it -- the lane buffers, the cells' memory, the per-block step order.  Each
    piece of work already is a function of its own (:func:`plant_step`, :func:`step_front`,
    :func:`step_back`, the recuperator's lanes); what is left here is their orchestration
    over one block, and a callee for it would take every one of those buffers across a call
    boundary inside the parallel loop (two reference-count operations per array per call,
    :func:`mgt_twin.thermo.jit.core_jit`) for no gain in clarity.
    """
    n = x.shape[0]
    n_samples = u.shape[0]
    n_y = out.shape[2]
    nx = x.shape[1]
    n_mem = 4 * MAX_CELLS + 3
    status_all = np.zeros(n, dtype=np.int64)
    n_blocks = max((n + LANES - 1) // LANES, min(n, n_threads))
    for b in prange(n_blocks):
        lo = b * n // n_blocks
        nl = (b + 1) * n // n_blocks - lo
        # private copies: every array the step is handed is reference-counted at each call
        # (an atomic on the array's header); on arrays both threads share, those atomics
        # bounce one cache line between the cores (256 engines: ~5 %, alternated runs)
        xb = x[lo:lo + nl].copy()
        pb = p[lo:lo + nl].copy()
        ue = u.copy()
        ca, cn, ct, cx, tt, tx = c_air.copy(), c_nu.copy(), ctab.copy(), cax.copy(), ttab.copy(), tax.copy()
        yb = np.zeros((nl, NY))              # columns the step does not write stay 0, as in ``out``
        cg = np.empty((nl, 2, 7))
        dtw = np.empty((nl, nx))
        st = np.zeros(nl, dtype=np.int64)
        pel = np.empty(nl)                   # each lane's power command of the step, for step_back
        st_all = np.zeros(nl, dtype=np.int64)
        n_cells = int(pb[0, P.N_CELLS])
        lanes = nl > 1
        entropy = True                       # every engine's isentropic outlets by the exact method
        for ln in range(nl):
            if int(pb[ln, P.REC_MODEL]) != recuperator.BOUNDED or int(pb[ln, P.N_CELLS]) != n_cells:
                lanes = False
            if int(pb[ln, P.ISEN_METHOD]) != isen.ENTROPY:
                entropy = False
        iso = np.empty((isen.ISO_ROWS, LANES))  # the isentropic lanes' inputs, answers and scratch
        ca3 = np.empty((1, 2, 7))               # the air's coefficients, as the lanes take them
        for r in range(2):
            for i in range(7):
                ca3[0, r, i] = ca[r, i]
        lb = np.zeros(recuperator.N_LANE_ROWS * LANES)     # the recuperator lanes' buffer
        tw = np.empty((MAX_CELLS, LANES))
        mem = np.empty((n_mem, LANES))
        dtl = np.empty((MAX_CELLS, LANES))
        wc = np.empty((MAX_CELLS, LANES))           # the walls' cold and hot shares, scratch
        wh = np.empty((MAX_CELLS, LANES))
        if lanes:
            for ln in range(nl):
                for r in range(n_mem):
                    mem[r, ln] = xb[ln, X.REC_E_C0 + r]
        for j in range(n_samples):
            st[:] = 0
            uj = row(ue, j)
            for k in range(steps_per_sample):
                for ln in range(nl):
                    xl = row(xb, ln)
                    pl = row(pb, ln)
                    yl = row(yb, ln)
                    cl = row(cg, ln)
                    p_el, m_f, st_ctl = control_tick(xl, pl, uj, xl[X.T_T_OUT], k == 0)
                    if lanes:
                        pel[ln] = p_el
                        st_f, t1e = front_match(xl, pl, ca, cn, ct, cx, tt, tx, uj[U.T_IN], uj[U.P_IN],
                                                uj[U.P_AMB], m_f, yl, cl)
                        st[ln] |= st_ctl | st_f
                        iso[isen.W_T_IN, ln] = t1e
                        iso[isen.W_PR, ln] = yl[Y.PR_C]
                        iso[isen.W_ETA, ln] = yl[Y.ETA_C]
                        iso[isen.W_GUESS, ln] = xl[X.T_IS_C]
                        iso[isen.W_R, ln] = r_air
                    else:
                        st[ln] |= st_ctl | plant_step(xl, pl, ca, cn, r_air, r_nu, ct, cx, tt, tx, uj[U.T_IN],
                                                      uj[U.P_IN], uj[U.P_AMB], p_el, m_f, yl, cl, row(dtw, ln))
                if lanes:
                    # the compressors' isentropic outlets side by side (Eqs. 5-7), then each
                    # engine's compressor casing, and the recuperators' inputs
                    if entropy:
                        isen.entropy_lanes(ca3, False, iso, nl, False)
                    else:
                        for ln in range(nl):
                            iso[isen.W_H_SS, ln], iso[isen.W_H_IN, ln], iso[isen.W_T_IS, ln] = compressor.outlet(
                                ca, r_air, iso[isen.W_T_IN, ln], iso[isen.W_PR, ln], iso[isen.W_ETA, ln],
                                int(pb[ln, P.ISEN_METHOD]), iso[isen.W_GUESS, ln])
                    for ln in range(nl):
                        xl = row(xb, ln)
                        pl = row(pb, ln)
                        yl = row(yb, ln)
                        st[ln] |= front_finish(xl, pl, ca, yl, iso[isen.W_H_SS, ln], iso[isen.W_H_IN, ln],
                                               iso[isen.W_T_IS, ln])
                        m_c, t2, m_g, t5, ua = rec_inputs(pl, yl)
                        recuperator.lane_inputs(lb, ln, n_cells, m_c, t2, m_g, t5, row(cg, ln), ua, _wall_capacity(pl),
                                                pl[P.FX_G_REC_LOSS], pl[P.T_AMB])
                        for i in range(n_cells):
                            tw[i, ln] = xl[X.T_W0 + i]
                    recuperator.step_lanes(nl, n_cells, ca, cg, lb, tw, mem, dtl, wc, wh, MAX_CELLS)
                    for ln in range(nl):
                        yl = row(yb, ln)
                        dl = row(dtw, ln)
                        for i in range(n_cells):
                            dl[i] = dtl[i, ln]
                        t3n, _, _, _, _ = recuperator.lane_outputs(lb, ln)
                        st_b, r_gas = back_start(row(pb, ln), ca, r_air, r_nu, row(cg, ln), yl, dl, t3n, False)
                        st[ln] |= st_b
                        iso[isen.W_T_IN, ln] = yl[Y.T4]
                        iso[isen.W_PR, ln] = yl[Y.PR_T]
                        iso[isen.W_ETA, ln] = yl[Y.ETA_T]
                        iso[isen.W_GUESS, ln] = xb[ln, X.T_IS_T]
                        iso[isen.W_R, ln] = r_gas
                    # the turbines' isentropic outlets side by side (Eqs. 5, 6, 10), then the rest
                    if entropy:
                        isen.entropy_lanes(cg, True, iso, nl, True)
                    else:
                        for ln in range(nl):
                            iso[isen.W_H_SS, ln], iso[isen.W_H_IN, ln], iso[isen.W_T_IS, ln] = turbine.outlet(
                                row(cg, ln), iso[isen.W_R, ln], iso[isen.W_T_IN, ln], iso[isen.W_PR, ln],
                                iso[isen.W_ETA, ln], int(pb[ln, P.ISEN_METHOD]), iso[isen.W_GUESS, ln])
                    for ln in range(nl):
                        t3n, t6n, q_c, _, q_rl = recuperator.lane_outputs(lb, ln)
                        st[ln] |= back_finish(row(xb, ln), row(pb, ln), ca, cn, pel[ln], row(yb, ln), row(cg, ln),
                                              row(dtw, ln), t3n, t6n, q_c, q_rl, iso[isen.W_H_SS, ln],
                                              iso[isen.W_H_IN, ln], iso[isen.W_T_IS, ln])
                if k == 0:
                    for ln in range(nl):
                        _record(out, lo + ln, j, row(yb, ln), row(xb, ln), uj, n_y,
                                t0 + j * steps_per_sample * pb[ln, P.DT])
            for ln in range(nl):
                out[lo + ln, j, Y.STATUS] = st[ln]
                st_all[ln] |= st[ln]
        if lanes:
            for ln in range(nl):
                for r in range(n_mem):
                    xb[ln, X.REC_E_C0 + r] = mem[r, ln]
        for ln in range(nl):
            for i in range(nx):                 # the state, and the parameters the effect
                x[lo + ln, i] = xb[ln, i]       # channels move (a ramp's multiplier), back
            for i in range(p.shape[1]):
                p[lo + ln, i] = pb[ln, i]
            status_all[lo + ln] = st_all[ln]
    return status_all
