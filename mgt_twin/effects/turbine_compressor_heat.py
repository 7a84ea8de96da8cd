"""Turbine-casing heat reaching the compressor inlet flow (diabatic compression).

Physics of the MICRO-10 test bench: compressor and turbine sit back to back on one short
shaft in a common housing.  Besides the casing-to-casing coupling the paper models (Eq. 8,
heat into the compressor *outlet* volume), heat is conducted from the hot turbine scroll
through the shared housing, the bearing carrier and the shaft into the compressor's
intake duct and impeller eye, and convected into the air *before and during* the
compression.  The compressor inlet thermocouple sits upstream, so it does not see it.

Effect on the cycle: the air enters the impeller warmer than measured, so at the same
mechanical speed its corrected speed N/sqrt(T) is lower and the map gives a lower
pressure ratio (and less corrected flow); the outlet temperature rises both because the
inlet is warmer and because compressing warmer air takes more work per unit pressure
ratio.  This is what the paper's adiabatic model misses (Fig. 7: compressor outlet
pressure error above 2 % at steady state, and an outlet-temperature error).

Model: Q = G * (T_turbine_casing - T_inlet) added to the inlet air enthalpy,
G = ``conductance_w_k`` (kernel channel ``P.FX_G_INLET``).  The heat that enters the air
leaves the turbine casing: the kernel subtracts it in the casing's energy balance (Eq. 11,
``Q_t,loss`` = ambient loss + conduction to the compressor casing + this heat), so the
engine's energy balance closes with the effect on.  It acts at once (no lag); the heat
soak through the housing with a time lag is ``intake_heat_soak``.

Default G = 2.5 W/K: measured on the shipped ``hot_start`` scenario (400 s, nominal
speed and fuel from 150 s) it gives ~1.5 kW into the intake at full load and lowers the
compressor outlet pressure at the end of the run by about 2.4 % (sensor band 0.2 %) and
raises the outlet temperature by about 9.5 K (band ~2.5 K) -- the paper's "> 2 %".
Sweep on the same run: G = 1 -> -0.87 %, 2 -> -1.87 %, 5 -> -5.1 %, 10 -> -11 %.
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class TurbineToCompressorHeat(Effect):
    """Conduction from the turbine casing into the compressor inlet flow, W/K."""

    name = "turbine_compressor_heat"
    parameters = (
        EffectParam("conductance_w_k", 2.5, "W/K", bounds=(0.0, 100.0), neutral=0.0, search=(0.0, 15.0), moderate=2.5,
                    why="15 W/K at the ~600 K casing-to-intake difference puts ~9 kW into the intake air, about the "
                        "engine's electrical output -- more than conduction through the shared housing, bearing carrier "
                        "and shaft can carry"),
    )
    # the default 2.5 W/K gives ~1.5 kW into the intake at full load (module docstring)
    acts_on = "P.FX_G_INLET (intake air before the compressor face; taken from the turbine casing, Eq. 11)"
    physics = "turbine-casing heat conducted into the compressor inlet flow (diabatic compression)"
    signature = {"compressor_outlet_pressure": -1, "compressor_outlet_temperature": +1, "air_mass_flow": -1}

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_G_INLET] += self.params["conductance_w_k"]
