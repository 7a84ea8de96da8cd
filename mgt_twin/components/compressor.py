"""Centrifugal compressor (paper Eqs. 4-8).

Quasi-steady aerodynamics (no fluid inertia in the small control volume): the map gives
pressure ratio, corrected flow and isentropic efficiency from beta and corrected speed
(Eq. 4); the isentropic outlet follows Eqs. (5)-(6); the steady-state outlet enthalpy
Eq. (7); and the virtual casing with its heat input from the turbine, Eq. (8), makes the
outlet temperature a state.
"""
from __future__ import annotations

import numpy as np

from ..thermo.isentropic import compression_h
from ..thermo.jit import core_jit
from ..thermo.nasa7 import h_scalar
from .map_lookup import lookup_d


@core_jit(inline=True)
def operating_point_d(tab, ax, omega: float, omega_nom: float, t_in: float, p_in: float, beta: float,
                      t_ref: float, p_ref: float, flow_scale: float):
    """Eq. (4) with the slopes along the speed line: (pr, m_air, eta_is, n_norm, status, dpr/dbeta,
    dm_air/dbeta).  The slopes give the matching's Newton step its exact derivative.

    ``n_norm`` = (N / sqrt(T_in/T_ref)) / N_nom, the map's normalised corrected speed.
    """
    theta = t_in / t_ref
    n_norm = omega / omega_nom / theta ** 0.5
    pr, wc, eta, status, dpr, dwc = lookup_d(tab, ax, n_norm, beta)
    k = flow_scale * (p_in / p_ref) / theta ** 0.5
    m = wc * k
    return pr, m, eta, n_norm, status, dpr, dwc * k


@core_jit
def operating_point(tab, ax, omega: float, omega_nom: float, t_in: float, p_in: float, beta: float,
                    t_ref: float, p_ref: float, flow_scale: float):
    """Eq. (4): (pr, m_air, eta_is, n_norm, status) at ``beta``."""
    pr, m, eta, n_norm, status, _, _ = operating_point_d(tab, ax, omega, omega_nom, t_in, p_in, beta, t_ref,
                                                         p_ref, flow_scale)
    return pr, m, eta, n_norm, status


@core_jit(inline=True)
def outlet(c_air: np.ndarray, r_air: float, t_in: float, pr: float, eta: float, method: int, t_is_guess: float):
    """Eqs. (5)-(7): (h_ss,out, h_in = h(T_in), T_is); the specific work is h_ss,out - h_in.

    Only the enthalpy: Eq. (8) takes h_ss,out, and the outlet temperature is the casing state.
    ``t_is_guess`` (> 0: last step's T_is) starts the isentropic Newton (thermo.isentropic.compression_h).
    """
    h_in = h_scalar(c_air, t_in)
    h_ss, _, t_is = compression_h(c_air, r_air, t_in, h_in, pr, eta, method, t_is_guess)
    return h_ss, h_in, t_is


@core_jit(inline=True)
def casing_rate(c_air: np.ndarray, m: float, h_ss: float, t_out: float, q_tc: float, capacity: float) -> float:
    """Eq. (8): dT_out/dt = [m (h_ss,out - h_out) + Q_t-c] / (m_c c_c)."""
    return (m * (h_ss - h_scalar(c_air, t_out)) + q_tc) / capacity
