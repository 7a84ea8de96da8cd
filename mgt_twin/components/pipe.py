"""Pipes and lumped pressure losses (paper Eqs. 17 and 21)."""
from __future__ import annotations

from ..thermo.jit import core_jit


@core_jit(inline=True)
def corrected_flow(m: float, t_in: float, p_in: float, t_ref: float, p_ref: float) -> float:
    """m_corr = m sqrt(T_in/T_ref) / (p_in/p_ref), as defined under Eq. (21).

    Evaluated as m (sqrt(T_in/T_ref) p_ref) / p_in: one division after p_in is known, where
    the matching's chain runs through p_in (the factor in brackets is ready long before)."""
    return m * ((t_in / t_ref) ** 0.5 * p_ref) / p_in


@core_jit
def outlet_pressure(p_in: float, t_in: float, m: float, a: float, b: float, t_ref: float, p_ref: float) -> float:
    """Eq. (21): p_out = p_in - (a m_corr^2 + b m_corr) p_in."""
    mc = corrected_flow(m, t_in, p_in, t_ref, p_ref)
    return p_in * (1.0 - (a * mc * mc + b * mc))


@core_jit(inline=True)
def inlet_pressure(p_out: float, t_in: float, m: float, a: float, b: float, t_ref: float, p_ref: float) -> float:
    """Inverse of Eq. (21): the inlet pressure that gives ``p_out``, exactly.

    Needed downstream of the turbine, where the matching knows the discharge pressure
    and walks the losses back upstream.  With k m = m sqrt(T_in/T_ref) p_ref (the corrected
    flow times p_in), Eq. (21) is p_out = p_in - a (k m)^2 / p_in - b k m, a quadratic in
    p_in whose positive root is taken (one square root, where a fixed point would take 4
    passes of 3 divisions each on the matching's serial chain and stop ~1e-9 short).
    """
    km = m * (t_in / t_ref) ** 0.5 * p_ref
    q = p_out + b * km
    return 0.5 * (q + (max(q * q + 4.0 * a * km * km, 0.0)) ** 0.5)


@core_jit(inline=True)
def outlet_pressure_d(p_in: float, dp_in: float, t_in: float, m: float, dm: float, a: float, b: float,
                      t_ref: float, p_ref: float):
    """:func:`outlet_pressure` and its differential: (p_out, dp_out) for changes (dp_in, dm).

    With k = sqrt(T_in/T_ref) p_ref, Eq. (21) reads p_out = p_in - a (k m)^2 / p_in - b k m, so
    dp_out = (1 + a m_corr^2) dp_in - (2 a m_corr + b) k dm.
    """
    k = (t_in / t_ref) ** 0.5 * p_ref
    mc = m * k / p_in                # corrected_flow, k shared
    return p_in * (1.0 - (a * mc * mc + b * mc)), (1.0 + a * mc * mc) * dp_in - (2.0 * a * mc + b) * k * dm


@core_jit(inline=True)
def inlet_pressure_d(p_out: float, dp_out: float, t_in: float, m: float, dm: float, a: float, b: float,
                     t_ref: float, p_ref: float):
    """:func:`inlet_pressure` and its differential: (p_in, dp_in), by the implicit function of
    :func:`outlet_pressure_d` at the inlet pressure found."""
    p_in = inlet_pressure(p_out, t_in, m, a, b, t_ref, p_ref)
    k = (t_in / t_ref) ** 0.5 * p_ref
    mc = m * k / p_in                # corrected_flow, k shared
    return p_in, (dp_out + (2.0 * a * mc + b) * k * dm) / (1.0 + a * mc * mc)
