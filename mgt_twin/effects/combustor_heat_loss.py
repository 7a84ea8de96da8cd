"""Heat lost through the combustor casing.

Physics: the paper's liner balance (Eq. 19) is adiabatic; a real casing conducts and
radiates part of the heat release away, Q = G (T4 - T_amb).  At the measured fuel the
TIT, and after it TOT and power, fall -- the same direction as a lower combustion
efficiency, but growing with the TIT instead of with the fuel flow.

Channel: heat site ``combustor`` (node of Eq. 19), Q = G (T_amb - T4), to the test cell.
"""
from __future__ import annotations

import numpy as np

from ..model.channels import SITE_COMBUSTOR
from ..model.layout import TSEL
from .base import Effect, EffectParam, register, use_heat_site


@register
class CombustorHeatLoss(Effect):
    name = "combustor_heat_loss"
    parameters = (
        EffectParam("conductance_w_k", 1.5, "W/K", bounds=(0.0, 100.0), neutral=0.0, search=(0.0, 5.0), moderate=1.5,
                    why="5 W/K at ~700 K above the cell is ~3.5 kW, ~9 % of the fuel power: the most a lagged combustor "
                        "casing of ~0.2 m2 can shed"),
    )
    acts_on = "heat site combustor (liner node, Eq. 19), to the test cell"
    physics = "combustor casing loses heat to the test cell, Q = G (T4 - T_amb)"
    signature = {"turbine_inlet_temperature": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        use_heat_site(p, SITE_COMBUSTOR, g=self.params["conductance_w_k"], a=TSEL.T_AMB, b=TSEL.T4, by=self.name)
