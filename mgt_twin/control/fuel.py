"""Fuel controller: PI on the measured turbine outlet temperature (paper Fig. 3, Fig. 12).

Two modes.  OPEN_LOOP passes a given fuel flow through (the paper's Fig. 8 validation
feeds the measured fuel flow); CLOSED_LOOP holds TOT at TOT_ref:

    e_k = TOT_ref - TOT_meas,k;   m_f,k = clip(I_k + K_p e_k, m_min, m_max);
    I_{k+1} = I_k + K_i e_k T_s   unless that winds further into an active limit.

In open loop the integrator tracks the applied flow, so switching modes is bumpless.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..thermo.jit import core_jit

OPEN_LOOP = 0
CLOSED_LOOP = 1


@core_jit
def update(integ: float, tot_meas: float, tot_ref: float, mode: int, m_f_open: float, kp: float, ki: float,
           m_min: float, m_max: float, ts: float):
    """One controller tick: returns (m_f, new integrator, at_limit)."""
    e = tot_ref - tot_meas
    if mode == OPEN_LOOP:
        m = min(max(m_f_open, m_min), m_max)
        return m, m - kp * e, m != m_f_open
    u = integ + kp * e
    limited = False
    if u > m_max:
        u = m_max
        limited = True
    elif u < m_min:
        u = m_min
        limited = True
    if not (limited and ((u >= m_max and e > 0.0) or (u <= m_min and e < 0.0))):
        integ = integ + ki * e * ts
    return u, integ, limited


@dataclass
class FuelController:
    """Stateful wrapper of :func:`update` (ROS node, tests); the kernel calls the same law."""

    kp: float
    ki: float
    m_min: float
    m_max: float
    ts: float
    integ: float = 0.0
    limited: bool = False

    @classmethod
    def from_config(cls, cfg) -> "FuelController":
        return cls(kp=cfg["fuel_controller.kp_kg_s_per_k"], ki=cfg["fuel_controller.ki_kg_s2_per_k"],
                   m_min=cfg["fuel_controller.mf_min_kg_s"], m_max=cfg["fuel_controller.mf_max_kg_s"],
                   ts=1.0 / cfg["fuel_controller.rate_hz"])

    def reset(self, m_f: float) -> None:
        """Bumpless start at fuel flow ``m_f`` with zero error."""
        self.integ = m_f

    def step(self, tot_meas: float, tot_ref: float, mode: int, m_f_open: float = 0.0) -> float:
        m_f, self.integ, self.limited = update(self.integ, tot_meas, tot_ref, mode, m_f_open,
                                               self.kp, self.ki, self.m_min, self.m_max, self.ts)
        return m_f
