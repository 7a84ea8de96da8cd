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
from .base import Effect, register


@register
class RecuperatorFouling(Effect):
    name = "recuperator_fouling"
    defaults = {"ua_scale": 0.85, "rate_per_h": 0.0}
    bounds = {"ua_scale": (0.1, 1.5), "rate_per_h": (-10.0, 10.0)}
    neutral = {"ua_scale": 1.0, "rate_per_h": 0.0}
    search = {"ua_scale": (0.6, 1.02), "rate_per_h": (-1.0, 0.0)}
    why_range = {"ua_scale": "fouled recuperators lose 10-30 % of UA before cleaning (effectiveness 0.90 -> "
                             "~0.86); below 0.6 the TIT limit would stop the engine; +2 % covers the "
                             "calibration's UA uncertainty",
                 "rate_per_h": "UA lost per hour of running, as a fraction: up to 1/h (10 % in a 6 min run) for "
                               "accelerated sooting; real fouling over hundreds of hours is a constant within "
                               "one run (rate 0)"}
    units = {"ua_scale": "-", "rate_per_h": "1/h"}
    acts_on = "P.FX_UA (recuperator UA, Eqs. 12-16), ramped by P.FX_RAMP_RATE"
    physics = "deposits on the recuperator core lower UA and the effectiveness"
    moderate = {"ua_scale": 0.8, "rate_per_h": 0.0}
    signature = {"recuperator_cold_outlet_temperature": -1, "recuperator_hot_outlet_temperature": +1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_UA] *= self.params["ua_scale"]
        if self.params["rate_per_h"] != 0.0:
            p[:, P.FX_RAMP_CH] = P.FX_UA
            p[:, P.FX_RAMP_RATE] = self.params["rate_per_h"]
            p[:, P.FX_RAMP_BASE] = p[:, P.FX_UA]
