"""Simple further effects: degraded component efficiencies, recuperator heat loss."""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, register


@register
class EfficiencyScale(Effect):
    """Multiply the compressor and/or turbine isentropic efficiency (fouling, tip clearance).

    ``compressor`` and ``turbine`` are multipliers on the map efficiency (1 = unchanged).
    """

    name = "efficiency_scale"
    defaults = {"compressor": 1.0, "turbine": 1.0}
    bounds = {"compressor": (0.5, 1.1), "turbine": (0.5, 1.1)}
    neutral = {"compressor": 1.0, "turbine": 1.0}             # multiplier 1 = the map's efficiency
    search = {
        # fouling, erosion and tip clearance cost a worn compressor up to ~10-15 % of its
        # efficiency; a map more than ~3 % pessimistic would have been caught at calibration
        "compressor": (0.85, 1.03),
        # same for the turbine (tip clearance, deposits on the nozzle and blades)
        "turbine": (0.85, 1.03),
    }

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
    neutral = {"conductance_w_k": 0.0}                        # adiabatic shell, as in the paper
    # an unlagged shell of ~1 m2 loses at most ~20 W/m2K (natural convection + radiation at
    # ~500 K above the test cell), i.e. <= 20 W/K (~10 kW); lagging cuts this tenfold
    search = {"conductance_w_k": (0.0, 20.0)}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_G_REC_LOSS] = self.params["conductance_w_k"]
