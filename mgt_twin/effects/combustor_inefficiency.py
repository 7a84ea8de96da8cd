"""Lower combustion efficiency: part of the fuel leaves unburnt (CO, UHC).

Physics: at part load, with a worn injector or a lean-blow-out margin eaten up, the
burner releases less than m_f LHV eta_cc: the combustor heat release of Eq. (19) falls
and at the measured fuel flow the TIT, TOT and the power fall.

Channel: ``P.FX_ETA_CC`` (multiplier on ``combustor.eta_cc``).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class CombustorInefficiency(Effect):
    name = "combustor_inefficiency"
    parameters = (
        EffectParam("eta_scale", 0.97, "-", bounds=(0.5, 1.005), neutral=1.0, search=(0.9, 1.0), moderate=0.95,
                    why="a MILD burner at 0.995 (paper); 10 % unburnt would mean ~1 % CO in the exhaust, far beyond any "
                        "emission log; above 1 the burner would beat complete combustion"),
    )
    acts_on = "P.FX_ETA_CC (heat release of Eq. 19)"
    physics = "part of the fuel leaves unburnt: less heat release at the measured fuel flow"
    signature = {"turbine_inlet_temperature": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_CC] *= self.params["eta_scale"]
