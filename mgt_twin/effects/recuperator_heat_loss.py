"""Heat lost from the recuperator shell to the test cell.

Physics: the paper's recuperator (Eqs. 12-16) is adiabatic to the outside; a real, partly
lagged shell loses heat by natural convection and radiation, Q = G (T_wall - T_amb).  The
wall runs cooler, so both outlets are cooler and the TIT falls at the same fuel.  Channel
``P.FX_G_REC_LOSS`` (W/K, distributed over the wall cells).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class RecuperatorHeatLoss(Effect):
    """Heat lost from the recuperator wall to the test cell, Q = G (T_wall - T_amb), W/K."""

    name = "recuperator_heat_loss"
    parameters = (
        EffectParam("conductance_w_k", 3.0, "W/K", bounds=(0.0, 1000.0), neutral=0.0, search=(0.0, 20.0), moderate=12.0,
                    why="an unlagged shell of ~1 m2 loses at most ~20 W/m2K (natural convection + radiation at ~500 K above "
                        "the test cell), i.e. <= 20 W/K (~10 kW); lagging cuts this tenfold"),
    )
    acts_on = "P.FX_G_REC_LOSS (recuperator wall, Eq. 16)"
    physics = "recuperator shell loses heat to the test cell, Q = G (T_wall - T_amb)"
    signature = {"recuperator_cold_outlet_temperature": -1, "turbine_inlet_temperature": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_G_REC_LOSS] += self.params["conductance_w_k"]
