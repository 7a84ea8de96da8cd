"""Shaft, bearings, generator and power electronics (paper Eq. 20).

I omega d(omega)/dt = P_t - P_c - P_b - P_pe - P_el.  P_el is the electrical power the IRB
delivers to (positive) or draws from (negative, motoring) the DC bus; P_pe is the loss
of the PMSG (eta 99 %) and the power electronics (eta 95 %) between shaft and bus, so the
shaft gives up P_el + P_pe = P_el / (eta_gen eta_pe) when generating and receives
|P_el| eta_gen eta_pe when motoring.
"""
from __future__ import annotations

from ..thermo.jit import core_jit


@core_jit(inline=True)
def bearing_loss(omega: float, omega_nom: float, p_nom: float, exponent: float) -> float:
    """P_b = P_b,nom (N/N_nom)^n (the paper fixes P_b at the nominal point)."""
    return p_nom * (omega / omega_nom) ** exponent


@core_jit(inline=True)
def conversion_loss(p_el: float, eta_gen: float, eta_pe: float) -> float:
    """P_pe of Eq. (20): generator and power-electronics loss for an electrical power P_el."""
    eta = eta_gen * eta_pe
    return p_el / eta - p_el if p_el >= 0.0 else p_el * eta - p_el


@core_jit(inline=True)
def speed_rate(omega: float, inertia: float, p_t: float, p_c: float, p_b: float, p_pe: float, p_el: float) -> float:
    """Eq. (20) solved for d(omega)/dt."""
    return (p_t - p_c - p_b - p_pe - p_el) / (inertia * omega)


@core_jit(inline=True)
def balancing_power(p_t: float, p_c: float, p_b: float, eta_gen: float, eta_pe: float) -> float:
    """P_el that makes d(omega)/dt = 0 in Eq. (20) (speed held, as the IRB does at steady state)."""
    p_mech = p_t - p_c - p_b
    eta = eta_gen * eta_pe
    return p_mech * eta if p_mech >= 0.0 else p_mech / eta
