"""Simple further effects: degraded component efficiencies, recuperator heat loss."""
from __future__ import annotations

import numpy as np

from ..layout import P
from .base import Effect, register


@register
class EfficiencyScale(Effect):
    """Multiply the compressor and/or turbine isentropic efficiency (fouling, tip clearance).

    ``compressor`` and ``turbine`` are multipliers on the map efficiency (1 = unchanged).
    """

    name = "efficiency_scale"
    defaults = {"compressor": 1.0, "turbine": 1.0}
    bounds = {"compressor": (0.5, 1.1), "turbine": (0.5, 1.1)}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_C] = self.params["compressor"]
        p[:, P.FX_ETA_T] = self.params["turbine"]


@register
class RecuperatorHeatLoss(Effect):
    """Heat lost from the recuperator wall to the test cell, Q = G (T_wall - T_amb), W/K.

    The paper's recuperator is adiabatic to the outside; a real, partly lagged shell
    loses heat by natural convection and radiation.
    """

    name = "recuperator_heat_loss"
    defaults = {"conductance_w_k": 3.0}
    bounds = {"conductance_w_k": (0.0, 1000.0)}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_G_REC_LOSS] = self.params["conductance_w_k"]
