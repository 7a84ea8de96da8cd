"""Radial inflow turbine (paper Eqs. 9-11).

The pressure ratio follows from the compressor and the losses of the cycle; beta is found
from it on the current corrected-speed line, and corrected flow and efficiency from
(beta, corrected speed), Eq. (9).  Eq. (10) gives the steady-state outlet enthalpy and
the virtual casing with its heat loss, Eq. (11), makes the outlet temperature (TOT) a
state.  Q_t,loss here is everything the turbine casing loses: to ambient and, by
conduction, to the compressor (the Q_t-c of Eq. 8), so the two equations conserve energy.
"""
from __future__ import annotations

import numpy as np

from ..thermo.isentropic import expansion_h
from ..thermo.jit import core_jit
from ..thermo.nasa7 import h_scalar
from .map_lookup import beta_from_pr_d, lookup_d


@core_jit(inline=True)
def operating_point_d(tab, ax, omega: float, omega_nom: float, tit_design: float, t_in: float, p_in: float,
                      pr: float, t_ref: float, p_ref: float, flow_scale: float):
    """Eq. (9) with its slopes: (m_gas, eta_is, beta, n_norm, status, dm/dpr at fixed p_in, m/p_in).

    ``n_norm`` is the corrected speed relative to its design value
    N_nom / sqrt(TIT_design/T_ref), the normalisation of the map file.  The swallowed flow
    is linear in p_in, so dm = (dm/dpr) dpr + (m/p_in) dp_in: the matching's exact slope.
    """
    n_norm = (omega / omega_nom) / (t_in / tit_design) ** 0.5
    beta, st_b, dbeta = beta_from_pr_d(tab, ax, n_norm, pr)
    _, wc, eta, st, _, dwc = lookup_d(tab, ax, n_norm, beta)
    k = flow_scale / p_ref / (t_in / t_ref) ** 0.5     # off the matching's chain (t_in is a state)
    m = wc * k * p_in
    return m, eta, beta, n_norm, st | st_b, dwc * dbeta * k * p_in, wc * k


@core_jit
def operating_point(tab, ax, omega: float, omega_nom: float, tit_design: float, t_in: float, p_in: float,
                    pr: float, t_ref: float, p_ref: float, flow_scale: float):
    """Eq. (9): (m_gas, eta_is, beta, n_norm, status) at expansion ratio ``pr``."""
    m, eta, beta, n_norm, st, _, _ = operating_point_d(tab, ax, omega, omega_nom, tit_design, t_in, p_in, pr,
                                                       t_ref, p_ref, flow_scale)
    return m, eta, beta, n_norm, st


@core_jit(inline=True)
def outlet(c_gas: np.ndarray, r_gas: float, t_in: float, pr: float, eta: float, method: int, t_is_guess: float):
    """Eqs. (5), (6), (10): (h_ss,out, h_in = h(T_in), T_is); the specific work is h_in - h_ss,out.

    Only the enthalpy: Eq. (11) takes h_ss,out, and the outlet temperature (TOT) is the casing
    state.  ``t_is_guess`` as in :func:`mgt_twin.components.compressor.outlet`.
    """
    h_in = h_scalar(c_gas, t_in)
    h_ss, _, t_is = expansion_h(c_gas, r_gas, t_in, h_in, pr, eta, method, t_is_guess)
    return h_ss, h_in, t_is


@core_jit(inline=True)
def casing_rate(c_gas: np.ndarray, m: float, h_ss: float, t_out: float, q_loss: float, capacity: float) -> float:
    """Eq. (11): dT_out/dt = [m (h_ss,out - h_out) - Q_t,loss] / (m_t c_t)."""
    return (m * (h_ss - h_scalar(c_gas, t_out)) - q_loss) / capacity
