"""Turbine heat soaking into the intake air with a time lag.

Physics: heat from the hot turbine scroll reaches the intake duct and the impeller eye
through the housing, the bearing carrier and the shaft -- several kilograms of metal
between the two, so the heat arrives with the time constant of that metal, not at once
(``turbine_compressor_heat`` is the instantaneous limit).  After a load step the intake
keeps warming for minutes: the compressor's corrected speed N/sqrt(T) falls, the pressure
ratio and the air flow drift down while the inlet thermocouple, upstream, sees nothing.

Channel: heat site ``inlet`` of ``mgt_twin.model.channels``:
Q = G (T5 - T1) through a first-order lag of time constant ``tau_s``, taken from the
turbine casing (Eq. 11), so energy is conserved.
"""
from __future__ import annotations

import numpy as np

from ..model.channels import SITE_INLET, SITE_T_CASING
from ..model.layout import TSEL
from .base import Effect, EffectParam, register, use_heat_site


@register
class IntakeHeatSoak(Effect):
    name = "intake_heat_soak"
    parameters = (
        EffectParam("conductance_w_k", 2.5, "W/K", bounds=(0.0, 100.0), neutral=0.0, search=(0.0, 15.0), moderate=3.0,
                    why="as turbine_compressor_heat: above 15 W/K the intake would take ~9 kW, more than the shared housing "
                        "can conduct"),
        EffectParam("tau_s", 30.0, "s", bounds=(0.0, 3600.0), neutral=30.0, search=(5.0, 120.0), moderate=40.0,
                    why="a few kg of aluminium/steel between scroll and intake (m c ~ 2-5 kJ/K) over a conductance of "
                        "~50-100 W/K: tens of seconds; beyond 2 min a run of minutes cannot tell the lag from a constant; "
                        "below 5 s it is instantaneous conduction, which is turbine_compressor_heat (so the two candidates "
                        "do not overlap)"),
    )
    # with no conductance the lag is irrelevant: any tau is neutral; 30 s is a mid-range start
    acts_on = "heat site inlet (intake air before the compressor face), taken from the turbine casing"
    physics = "turbine heat reaches the intake through the housing with a lag (heat soak)"
    shape_params = ("tau_s",)      # neutral value arbitrary (no effect without conductance)
    signature = {"compressor_outlet_pressure": -1, "compressor_outlet_temperature": +1, "air_mass_flow": -1}

    def apply(self, p: np.ndarray) -> None:
        use_heat_site(p, SITE_INLET, g=self.params["conductance_w_k"], a=TSEL.T5, b=TSEL.T1,
                      tau=self.params["tau_s"], src=SITE_T_CASING, by=self.name)
