"""Generator and power-electronics heat drawn into the intake air.

Physics: the MICRO-10's high-speed generator sits in the intake path and is cooled by the
incoming air, and the inverter's cooling air is often drawn from the same enclosure; a
fraction of the conversion loss P_pe of Eq. (20) (~0.6 kW at 10 kWe) warms the air after
the inlet thermocouple.  Same direction as diabatic compression, but growing with the
electrical power instead of the turbine temperature.

Channel: ``P.FX_GEN_TO_INLET`` (fraction of P_pe of the previous step into the intake air).
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class GeneratorHeatToIntake(Effect):
    name = "generator_heat_to_intake"
    parameters = (
        EffectParam("fraction", 0.5, "-", bounds=(0.0, 1.0), neutral=0.0, search=(0.0, 1.0), moderate=0.8,
                    why="0 (ducted away) to 1 (all of generator and inverter loss into the intake): the physical limits"),
    )
    acts_on = "P.FX_GEN_TO_INLET (intake air before the compressor face, from P_pe of Eq. 20)"
    physics = "part of the generator + power-electronics loss warms the intake air"
    signature = {"compressor_outlet_pressure": -1, "compressor_outlet_temperature": +1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_GEN_TO_INLET] += self.params["fraction"]
