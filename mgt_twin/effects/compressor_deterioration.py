"""Compressor deterioration: efficiency and flow capacity below the map.

Physics: fouling of the impeller and diffuser (oil mist, dust past the filter) roughens
the blades and narrows the passages: the isentropic efficiency (Eqs. 5-7) falls and the
corrected flow at a given speed and beta (Eq. 4) falls with it, typically in a ratio of
about 1:1 to 2:1.  Higher outlet temperature, less air.

Channels: ``P.FX_ETA_C`` and ``P.FX_FLOW_C`` (multipliers).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class CompressorDeterioration(Effect):
    name = "compressor_deterioration"
    parameters = (
        EffectParam("efficiency", 0.97, "-", bounds=(0.5, 1.1), neutral=1.0, search=(0.85, 1.03), moderate=0.96,
                    why="fouling costs up to ~10-15 %; a map more than ~3 % pessimistic would have been caught at "
                        "calibration"),
        EffectParam("flow", 0.98, "-", bounds=(0.5, 1.5), neutral=1.0, search=(0.9, 1.05), moderate=0.96,
                    why="fouled compressors lose up to ~10 % of flow capacity; +5 % covers the scaling of the generic map"),
    )
    acts_on = "P.FX_ETA_C (Eqs. 5-7), P.FX_FLOW_C (Eq. 4)"
    physics = "fouled compressor: lower isentropic efficiency and corrected flow"
    signature = {"compressor_outlet_pressure": -1, "air_mass_flow": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_C] *= self.params["efficiency"]
        p[:, P.FX_FLOW_C] *= self.params["flow"]
