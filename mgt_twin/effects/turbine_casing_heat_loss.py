"""Extra heat loss of the turbine casing to the test cell.

Physics: the calibrated casing loss (``turbine.g_loss_w_k``) stands for a lagged volute.
Missing or wet lagging, or a cooling draught across the test cell, adds a loss
Q = G (T5 - T_amb) from the casing node of Eq. (11): the casing (the TOT thermocouple's
gas) runs cooler, less heat reaches the recuperator, and at the same fuel the TIT falls.

Channel: heat site ``t_casing``, Q = G (T_amb - T5) into the casing, from the test cell.
"""
from __future__ import annotations

import numpy as np

from ..model.channels import SITE_T_CASING
from ..model.layout import TSEL
from .base import Effect, EffectParam, register, use_heat_site


@register
class TurbineCasingHeatLoss(Effect):
    name = "turbine_casing_heat_loss"
    parameters = (
        EffectParam("conductance_w_k", 3.0, "W/K", bounds=(0.0, 200.0), neutral=0.0, search=(0.0, 10.0), moderate=4.0,
                    why="an unlagged volute of ~0.3 m2 at ~20 W/m2K (convection + radiation) is ~6 W/K; 10 W/K with a "
                        "draught across the cell"),
    )
    acts_on = "heat site t_casing (turbine casing node, Eq. 11), to the test cell"
    physics = "extra heat loss of the turbine casing to the test cell, Q = G (T5 - T_amb)"
    signature = {"turbine_outlet_temperature": -1, "recuperator_cold_outlet_temperature": -1}

    def apply(self, p: np.ndarray) -> None:
        use_heat_site(p, SITE_T_CASING, g=self.params["conductance_w_k"], a=TSEL.T_AMB, b=TSEL.T5, by=self.name)
