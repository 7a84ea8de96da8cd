"""The arithmetic of the kernel's generic effect channels (``P.FX_*``, see ``layout.py``).

Each function here is called from one short site in :func:`mgt_twin.model.kernel.plant_step`
or ``_cycle_residual``, so the component equations (``components/``) stay as the paper
writes them and an effect in ``mgt_twin/effects/`` is nothing but values in these columns.
With every channel at its neutral value (``layout.FX_NEUTRAL``) each function returns its
input unchanged to the last bit (x * 1.0, x + 0.0 and untaken branches), so the neutral
twin is the baseline twin (``test/test_channels.py``).

Channels and where they act:

* heat sites (``HEAT_SITES``): the intake air (before the compressor face, so the inlet
  thermocouple does not see it), the compressor casing (Eq. 8), the combustor liner
  (Eq. 19), the turbine casing (Eq. 11) and the recuperator wall (Eq. 16).  Each takes
  ``Q = Q0 + G (T_A - T_B)`` with two cycle temperatures, optionally through a first-order
  lag of time constant TAU (a heat soak: state ``X.Q_LAG_*``, scaled with the heat
  capacities in steady solves), and takes it from a node (``SRC``) or from the test cell.
  Heat taken from a node is subtracted there, so the energy balance closes
  (:meth:`mgt_twin.model.steady.SteadyPoint.energy_balance_residual`);
* extra intake and exhaust losses ``dp = dp_ref (m/M_REF)^2 (T/T_REF) (P_REF/p)`` -- a
  velocity-head loss, rho v^2/2 ~ m^2 R T / p, at a fixed area;
* a leak from the compressor delivery (station 2) to the recuperator hot outlet (station 6),
  ``m = C sqrt(p2 - p6)`` (an orifice); it bypasses recuperator cold side, combustor and
  turbine and mixes into the exhaust before the T6 thermocouple;
* a ramp of one multiplier over the running time (progressing fouling);
* a fraction of the generator + power-electronics loss released into the intake air.

The leak and the intake loss use the previous step's flows (``X.M_LEAK``, ``X.M_AIR``):
one 10 ms step of delay keeps the matching a 1-D problem in beta, and at a steady state the
two are equal.
"""
from __future__ import annotations

import math

from ..components.combustor import products_coeffs
from ..components.recuperator import BOUNDED
from ..thermo.jit import core_jit
from ..thermo.nasa7 import h_scalar, t_from_h_scalar
from . import jitcache  # noqa: F401  (before the decorators: cache keyed to the layout)
from .layout import HEAT_FIELDS, HEAT_SITES, MAX_CELLS, TSEL, P, X, Y

SITE_INLET = 0
SITE_C_CASING = 1
SITE_COMBUSTOR = 2
SITE_T_CASING = 3
SITE_WALL = 4


@core_jit(inline=True)
def _temperature(sel: int, x, t_amb: float, t1: float, t2: float, t3: float, t4: float, t5: float,
                 t6: float, n_cells: int) -> float:
    if sel == TSEL.T_AMB:
        return t_amb
    if sel == TSEL.T1:
        return t1
    if sel == TSEL.T2:
        return t2
    if sel == TSEL.T3:
        return t3
    if sel == TSEL.T4:
        return t4
    if sel == TSEL.T5:
        return t5
    if sel == TSEL.T6:
        return t6
    s = 0.0
    n = max(min(n_cells, MAX_CELLS), 1)
    for k in range(n):
        s += x[X.T_W0 + k]
    return s / n


@core_jit(inline=True)
def heat_sites(p, x, t_amb: float, t1: float, t2: float, t3: float, t4: float, t5: float, t6: float,
               scale: float, y) -> None:
    """Heat delivered at every site this step into ``y[Y.Q_HX_INLET + s]`` (W) and the net heat
    from the test cell into ``y[Y.Q_FX_ENV]``; advances the lag states by one step."""
    env = 0.0
    n_cells = int(p[P.N_CELLS])
    for s in range(HEAT_SITES):
        c = P.FX_HEAT_INLET_Q0 + HEAT_FIELDS * s
        q0 = p[c]
        g = p[c + 1]
        tau = p[c + 4]
        if q0 == 0.0 and g == 0.0 and tau == 0.0:
            y[Y.Q_HX_INLET + s] = 0.0
            continue
        q = q0
        if g != 0.0:
            q += g * (_temperature(int(p[c + 2]), x, t_amb, t1, t2, t3, t4, t5, t6, n_cells)
                      - _temperature(int(p[c + 3]), x, t_amb, t1, t2, t3, t4, t5, t6, n_cells))
        if tau > 0.0:
            lag = X.Q_LAG_INLET + s
            if p[P.SPEED_HELD] != 0.0:
                # a steady solve: a first-order lag at rest passes its input through
                x[lag] = q
            else:
                q_now = x[lag]
                x[lag] += (1.0 - math.exp(-p[P.DT] / (tau * scale))) * (q - q_now)
                q = q_now
        y[Y.Q_HX_INLET + s] = q
        if int(p[c + 5]) == 0:
            env += q
    y[Y.Q_FX_ENV] = env


@core_jit(inline=True)
def node_heat(p, y, site: int) -> float:
    """Net effect heat into a node: its own site's heat minus what other sites draw from it."""
    q = y[Y.Q_HX_INLET + site]
    for s in range(HEAT_SITES):
        if int(p[P.FX_HEAT_INLET_SRC + HEAT_FIELDS * s]) == site and site != 0:
            q -= y[Y.Q_HX_INLET + s]
    return q


@core_jit(inline=True)
def ramp(p, x) -> None:
    """Progressing change of one multiplier: p[ch] = base (1 + rate t_run / 3600 s)."""
    rate = p[P.FX_RAMP_RATE]
    if rate != 0.0:
        p[int(p[P.FX_RAMP_CH])] = p[P.FX_RAMP_BASE] * (1.0 + rate * x[X.T_RUN] / 3600.0)


@core_jit(inline=True)
def velocity_head_loss(dp_ref: float, m: float, t: float, pr: float, p) -> float:
    """dp = dp_ref (m / M_REF)^2 (T / T_REF) (P_REF / p): rho v^2 / 2 at a fixed area."""
    mm = m / p[P.M_REF]
    return dp_ref * mm * mm * (t / p[P.T_REF]) * (p[P.P_REF] / pr)


@core_jit(inline=True)
def intake_pressure(p, x, t1: float, p1: float, y) -> float:
    """Pressure at the compressor face behind an extra intake (filter) loss; the inlet
    transducer reads upstream of it (``Y.P1`` stays the boundary value)."""
    k = p[P.FX_DP_INTAKE]
    if k == 0.0:
        y[Y.DP_INTAKE] = 0.0
        return p1
    dp = velocity_head_loss(k, x[X.M_AIR], t1, p1, p)
    y[Y.DP_INTAKE] = dp
    return p1 - dp


@core_jit(inline=True)
def exhaust_pressure(p, x, m_f: float, p_amb: float, y) -> float:
    """Discharge pressure seen by the exhaust pipe behind an extra back-pressure."""
    k = p[P.FX_DP_EXHAUST]
    if k == 0.0:
        y[Y.DP_EXHAUST] = 0.0
        return p_amb
    dp = velocity_head_loss(k, x[X.M_AIR] + m_f, x[X.T_REC_H_OUT], p_amb, p)
    y[Y.DP_EXHAUST] = dp
    return p_amb + dp


@core_jit(inline=True)
def begin_step(p, x) -> None:
    """Before the matching: the ramp, and the leak flow of the last step for the matching."""
    ramp(p, x)
    if p[P.FX_LEAK] != 0.0:
        p[P.FX_LEAK_NOW] = x[X.M_LEAK]


@core_jit(inline=True)
def leak_flow(p, p2: float, p6: float) -> float:
    """Orifice leak from station 2 to station 6: m = C sqrt(p2 - p6), kg/s."""
    c = p[P.FX_LEAK]
    if c == 0.0:
        return 0.0
    return c * math.sqrt(max(p2 - p6, 0.0))


@core_jit(inline=True)
def mix_leak(c_air, c_nu, m_a: float, m_f: float, m_g: float, t6: float, m_l: float, t2: float, c_gas) -> float:
    """Exhaust temperature after the leak air (at T2) mixes into the hot outlet stream.

    The mixture is the products at the overall fuel-air ratio m_f / m_a (mass-basis NASA-7
    coefficients mix linearly, Eqs. 1-3); ``c_gas`` is overwritten with it (the last use of
    the scratch array in the step).
    """
    h = m_g * h_scalar(c_gas, t6) + m_l * h_scalar(c_air, t2)
    products_coeffs(c_air, c_nu, m_f / m_a, c_gas)
    return t_from_h_scalar(c_gas, h / (m_g + m_l), t6)


@core_jit(inline=True)
def inlet_heat(p, x) -> float:
    """Generator + power-electronics loss released into the intake air (last step's), W."""
    f = p[P.FX_GEN_TO_INLET]
    return f * x[X.P_PE_LAST] if f != 0.0 else 0.0


@core_jit(inline=True)
def wall_heat(p, y, dtw, capacity: float) -> None:
    """Effect heat into the recuperator wall, spread evenly over its cells (Eq. 16)."""
    q = node_heat(p, y, SITE_WALL)
    if q != 0.0:
        n = int(p[P.N_CELLS]) if int(p[P.REC_MODEL]) == BOUNDED else 1
        for k in range(max(n, 1)):
            dtw[k] += q / capacity


@core_jit(inline=True)
def end_step(p, x, m_leak: float, p_pe: float) -> None:
    """After the integration: memories of the leak and the conversion loss, the run clock."""
    x[X.M_LEAK] = m_leak
    x[X.P_PE_LAST] = p_pe
    if p[P.SPEED_HELD] == 0.0 and p[P.WALL_FROZEN] == 0.0:
        x[X.T_RUN] += p[P.DT]


@core_jit(inline=True)
def compressor_lines(p, cax, n_norm: float, pr: float, m: float, eta: float):
    """Per-engine calibration of the compressor map (``P.CAL_*``): PR - 1 times
    ``CAL_PR_SCALE`` (1 + c1 d + c2 d^2), corrected flow and efficiency times
    (1 + c1 d + c2 d^2), d = n - 1 at the map's normalised corrected speed n (clamped to the
    map's speed range, as the lookup clamps it).  Zero at design speed, so the design point
    is untouched.  Why here and not in the table: the table is shared by every engine of an
    ensemble, and the calibration's Jacobian needs one engine per perturbed coefficient."""
    n = min(max(n_norm, cax[0]), cax[0] + cax[1] * (cax[2] - 1.0))
    d = n - 1.0
    f = p[P.CAL_PR_SCALE] * (1.0 + p[P.CAL_SPEED_PR_C1] * d + p[P.CAL_SPEED_PR_C2] * d * d)
    if f != 1.0:
        pr = 1.0 + (pr - 1.0) * f
    f = 1.0 + p[P.CAL_SPEED_FLOW_C1] * d + p[P.CAL_SPEED_FLOW_C2] * d * d
    if f != 1.0:
        m = m * f
    f = 1.0 + p[P.CAL_SPEED_ETA_C1] * d + p[P.CAL_SPEED_ETA_C2] * d * d
    if f != 1.0:
        eta = min(eta * f, 1.0)
    return pr, m, eta


@core_jit(inline=True)
def ua_flow_factor(p, m_g: float) -> float:
    """UA x (m_gas / M_REF)^n (``P.CAL_UA_FLOW_EXP``): the film coefficients of a
    recuperator rise with flow (n ~ 0.6-0.8 turbulent, ~0 for laminar microchannels), so
    one constant UA cannot hold both the part-load and the full-load effectiveness."""
    n = p[P.CAL_UA_FLOW_EXP]
    if n == 0.0:
        return 1.0
    return (max(m_g, 1e-4) / p[P.M_REF]) ** n
