"""Bearing and windage loss different from the calibrated one.

Physics: the foil-bearing and windage loss P_b of Eq. (20) is calibrated at the nominal
point (``shaft.bearing_loss_nominal_w``) and scaled with speed; a worn or misaligned
bearing, a rubbing seal or a higher cavity pressure raise it.  The IRB holds the speed,
so the extra loss comes out of the electrical power; the cycle temperatures hardly move.

Channel: ``P.FX_BEARING`` (multiplier on P_b).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class BearingWindageLoss(Effect):
    name = "bearing_windage_loss"
    parameters = (
        EffectParam("scale", 1.5, "-", bounds=(0.0, 10.0), neutral=1.0, search=(0.5, 3.0), moderate=1.8,
                    why="the calibrated ~0.5 kW is a fit to Table 1; half of it is a bearing in perfect condition, three "
                        "times (1.5 kW) a rubbing seal or failing foil"),
    )
    acts_on = "P.FX_BEARING (P_b of Eq. 20)"
    physics = "bearing and windage loss above (or below) the calibrated one"
    signature = {"electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_BEARING] *= self.params["scale"]
