"""Combustion chamber (paper Eqs. 18-19): single-step complete combustion, lumped liner.

The products' composition follows from the fuel-air ratio (see ``thermo/gas.py``); the
outlet temperature (TIT) is a state of the liner energy balance, Eq. (19), with sensible
enthalpies and the heat release m_f LHV eta_cc added explicitly.  The pressure drop
uses the corrected-flow correlation of Eq. (21).
"""
from __future__ import annotations

import numpy as np

from ..thermo.jit import core_jit
from ..thermo.nasa7 import h_scalar


@core_jit(inline=True)
def outlet_rate(c_air: np.ndarray, c_gas: np.ndarray, m_in: float, t_in: float, m_f: float, h_f: float,
                lhv: float, eta_cc: float, t_out: float, capacity: float) -> float:
    """Eq. (19): dT_out/dt = [m_in h_in + m_f (h_f + LHV eta_cc) - m_out h_out] / (m_cc c_cc)."""
    m_out = m_in + m_f
    return (m_in * h_scalar(c_air, t_in) + m_f * (h_f + lhv * eta_cc) - m_out * h_scalar(c_gas, t_out)) / capacity


@core_jit(inline=True)
def products_coeffs(c_air: np.ndarray, c_nu: np.ndarray, far: float, out: np.ndarray) -> None:
    """Mass-basis NASA coefficients of the products at fuel-air ratio ``far`` (Eq. 18)."""
    k = 1.0 / (1.0 + far)
    for r in range(2):
        for j in range(7):
            out[r, j] = (c_air[r, j] + far * c_nu[r, j]) * k
