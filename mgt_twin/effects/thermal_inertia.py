"""Wrong thermal inertia: the casings store more (or less) heat than assumed.

Physics: the heat capacities of the compressor and turbine casing nodes (Eqs. 8, 11) are
estimates (``assumed`` in the config: "~5 kg of aluminium", "~8 kg of steel"); how much of
the housing, shaft and mounts really takes part in a transient is uncertain by a factor of
two or more.  Steady states do not move; transients do: with more capacity T2 and TOT
follow a load change more slowly.

Channels: ``P.FX_CAP_C`` and ``P.FX_CAP_T`` (one multiplier on both casing heat capacities).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class ThermalInertia(Effect):
    name = "thermal_inertia"
    parameters = (
        EffectParam("scale", 2.0, "-", bounds=(0.05, 20.0), neutral=1.0, search=(0.5, 4.0), moderate=3.0,
                    why="the assumed casing masses could be half (only the thin walls take part) to four times (housing, "
                        "shaft and mounts follow the gas) of the estimate"),
    )
    acts_on = "P.FX_CAP_C, P.FX_CAP_T (casing heat capacities of Eqs. 8 and 11)"
    physics = "casing heat capacities differ from the assumed ones: slower or faster thermal transients"
    signature = {"compressor_outlet_temperature": -1, "recuperator_hot_outlet_temperature": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_CAP_C] *= self.params["scale"]
        p[:, P.FX_CAP_T] *= self.params["scale"]
