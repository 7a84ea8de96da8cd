"""Lower combustion efficiency: part of the fuel leaves unburnt (CO, UHC).

Physics: at part load, with a worn injector or a lean-blow-out margin eaten up, the
burner releases less than m_f LHV eta_cc: the combustor heat release of Eq. (19) falls
and at the measured fuel flow the TIT, TOT and the power fall.

Channel: ``P.FX_ETA_CC`` (multiplier on ``combustor.eta_cc``).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, register


@register
class CombustorInefficiency(Effect):
    name = "combustor_inefficiency"
    defaults = {"eta_scale": 0.97}
    bounds = {"eta_scale": (0.5, 1.005)}
    neutral = {"eta_scale": 1.0}
    search = {"eta_scale": (0.9, 1.0)}
    why_range = {"eta_scale": "a MILD burner at 0.995 (paper); 10 % unburnt would mean ~1 % CO in the exhaust, "
                              "far beyond any emission log; above 1 the burner would beat complete combustion"}
    units = {"eta_scale": "-"}
    acts_on = "P.FX_ETA_CC (heat release of Eq. 19)"
    physics = "part of the fuel leaves unburnt: less heat release at the measured fuel flow"
    moderate = {"eta_scale": 0.95}
    signature = {"turbine_inlet_temperature": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_CC] *= self.params["eta_scale"]
