"""Intake (filter) pressure loss between the inlet pressure tap and the compressor face.

Physics: the inlet transducer sits in the test-cell plenum, upstream of the intake filter
and silencer; their loss is a velocity head, dp = zeta rho v^2 / 2 ~ m^2 T / p at a fixed
area, growing with the square of the flow (and as the filter loads with dust).  The
compressor sees a lower inlet pressure than logged: at the same pressure ratio every
downstream pressure falls by the same fraction, and the air flow with it.

Channel: ``P.FX_DP_INTAKE`` = the loss in Pa at the reference flow (``design.exhaust_flow_kg_s``)
and the reference T, p of the corrected quantities, scaled as m^2 T / p.
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class IntakePressureLoss(Effect):
    name = "intake_pressure_loss"
    parameters = (
        EffectParam("dp_pa", 1000.0, "Pa at design flow",
                    bounds=(0.0, 20000.0), neutral=0.0, search=(0.0, 3000.0), moderate=1000.0,
                    why="a clean panel filter and silencer lose ~0.3-1 kPa at design flow, a loaded one 2-3 kPa (the "
                        "change-out criterion); beyond 3 kPa the filter alarm trips"),
    )
    acts_on = "P.FX_DP_INTAKE (compressor face pressure, before Eq. 4)"
    physics = "filter and silencer loss upstream of the compressor face, dp ~ m^2 T / p"
    signature = {"compressor_outlet_pressure": -1, "recuperator_cold_outlet_pressure": -1, "electrical_power": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_DP_INTAKE] += self.params["dp_pa"]
