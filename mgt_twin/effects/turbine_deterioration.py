"""Turbine deterioration: efficiency and flow capacity different from the map.

Physics: tip-clearance growth and blade erosion lower the isentropic efficiency
(Eq. 10); deposits on the nozzle vanes narrow the throat (flow capacity down), erosion
widens it (up).  The swallowing capacity (Eq. 9) sets the pressure ratio the compressor
must deliver at a given flow: a wider throat lowers every cold-side pressure.

Channels: ``P.FX_ETA_T`` and ``P.FX_FLOW_T`` (multipliers).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class TurbineDeterioration(Effect):
    name = "turbine_deterioration"
    parameters = (
        EffectParam("efficiency", 0.97, "-", bounds=(0.5, 1.1), neutral=1.0, search=(0.85, 1.03), moderate=0.97,
                    why="tip clearance and erosion cost up to ~10-15 %; +3 % covers the mean-line map"),
        EffectParam("flow_capacity", 1.03, "-", bounds=(0.5, 1.5), neutral=1.0, search=(0.9, 1.1), moderate=1.04,
                    why="+-10 %: nozzle deposits or erosion, and the uncertainty of the mean-line swallowing capacity"),
    )
    acts_on = "P.FX_ETA_T (Eq. 10), P.FX_FLOW_T (Eq. 9)"
    physics = "worn turbine: lower isentropic efficiency, changed swallowing capacity"
    signature = {"compressor_outlet_pressure": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_T] *= self.params["efficiency"]
        p[:, P.FX_FLOW_T] *= self.params["flow_capacity"]
