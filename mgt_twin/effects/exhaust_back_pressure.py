"""Exhaust back-pressure: a stack, silencer or heat-recovery boiler behind the engine.

Physics: the twin discharges at ``ambient.p_pa``; a real installation adds a velocity-head
loss behind the recuperator, dp ~ m^2 T / p.  The turbine expands to a higher back
pressure: less expansion ratio, less turbine work, lower electrical power and a hotter
turbine outlet at the same fuel; every hot-side pressure rises.

Channel: ``P.FX_DP_EXHAUST`` = the back-pressure in Pa at the reference flow, m^2 T / p.
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class ExhaustBackPressure(Effect):
    name = "exhaust_back_pressure"
    parameters = (
        EffectParam("dp_pa", 2000.0, "Pa at design flow",
                    bounds=(0.0, 30000.0), neutral=0.0, search=(0.0, 5000.0), moderate=2500.0,
                    why="a stack and silencer add ~0.5-1 kPa, a heat-recovery boiler 2-4 kPa; micro turbines are specified "
                        "for at most ~5 kPa back-pressure"),
    )
    acts_on = "P.FX_DP_EXHAUST (discharge pressure of the exhaust pipe, Eq. 21)"
    physics = "back-pressure behind the recuperator lowers the turbine expansion ratio"
    signature = {"recuperator_hot_outlet_pressure": +1, "turbine_outlet_pressure": +1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_DP_EXHAUST] += self.params["dp_pa"]
