"""Recuperator cold-to-hot leak: compressed air bypassing the engine through a cracked core.

Physics: a cracked braze joint or a worn seal between the high-pressure air side and the
low-pressure gas side lets compressed air flow straight into the exhaust, an orifice law
m_leak = C sqrt(p2 - p6).  That air is compressed but does no work in the turbine: at the
same speed the compressor delivers the same flow, less reaches the turbine, the turbine
power and the electrical power fall, and the cool leak air mixes into the exhaust (T6 down).

Channel: ``P.FX_LEAK`` = C in kg/s per sqrt(Pa), from ``leak_g_s`` = the leak at a pressure
difference of 100 kPa (C = leak_g_s / 1000 / sqrt(1e5 Pa)).
"""
from __future__ import annotations

import math

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register

DP_SPEC_PA = 1.0e5          # the pressure difference at which the leak is stated (unit definition)


@register
class RecuperatorLeak(Effect):
    name = "recuperator_leak"
    parameters = (
        EffectParam("leak_g_s", 3.0, "g/s at 100 kPa", bounds=(0.0, 100.0), neutral=0.0, search=(0.0, 8.0), moderate=3.0,
                    why="8 g/s at 100 kPa is ~6 % of the 160 g/s at the ~160 kPa design difference; beyond that the power "
                        "loss is gross and the leak would be heard"),
    )
    acts_on = "P.FX_LEAK (station 2 -> station 6; matching, recuperator, combustor, turbine flows)"
    physics = "compressed air leaks across the recuperator core into the exhaust, m = C sqrt(dp)"
    signature = {"electrical_power": -1, "recuperator_hot_outlet_temperature": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_LEAK] += self.params["leak_g_s"] * 1e-3 / math.sqrt(DP_SPEC_PA)
