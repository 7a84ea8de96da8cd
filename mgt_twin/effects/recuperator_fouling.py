"""Recuperator fouling: the heat-transfer coefficient UA down, constant or progressing.

Physics: soot, oil mist and dust on the fins of the microchannel core add a conduction
resistance on both sides: UA (Eqs. 12-16) falls, the effectiveness drops, the air enters
the combustor cooler (lower T3) and the exhaust leaves hotter (higher T6); at the same
fuel the TIT falls.  ``rate_per_h`` lets UA fall during the run (a ramp on the
multiplier, ``P.FX_RAMP_*``: progressing fouling, e.g. a sooting rich-burn test).

Channel: ``P.FX_UA`` (multiplier on UA), ramped by ``P.FX_RAMP_RATE`` per hour of running.
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class RecuperatorFouling(Effect):
    name = "recuperator_fouling"
    parameters = (
        EffectParam("ua_scale", 0.85, "-", bounds=(0.1, 1.5), neutral=1.0, search=(0.6, 1.02), moderate=0.8,
                    why="fouled recuperators lose 10-30 % of UA before cleaning (effectiveness 0.90 -> ~0.86); below 0.6 "
                        "the TIT limit would stop the engine; +2 % covers the calibration's UA uncertainty"),
        EffectParam("rate_per_h", 0.0, "1/h", bounds=(-10.0, 10.0), neutral=0.0, search=(-1.0, 0.0), moderate=0.0,
                    why="UA lost per hour of running, as a fraction: up to 1/h (10 % in a 6 min run) for accelerated "
                        "sooting; real fouling over hundreds of hours is a constant within one run (rate 0)"),
    )
    acts_on = "P.FX_UA (recuperator UA, Eqs. 12-16), ramped by P.FX_RAMP_RATE"
    physics = "deposits on the recuperator core lower UA and the effectiveness"
    signature = {"recuperator_cold_outlet_temperature": -1, "recuperator_hot_outlet_temperature": +1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_UA] *= self.params["ua_scale"]
        if self.params["rate_per_h"] != 0.0:
            p[:, P.FX_RAMP_CH] = P.FX_UA
            p[:, P.FX_RAMP_RATE] = self.params["rate_per_h"]
            p[:, P.FX_RAMP_BASE] = p[:, P.FX_UA]
