"""Degraded compressor and turbine efficiency together (fouling, erosion, tip clearance).

Physics: a worn machine converts less of its work into pressure (compressor) or less of
the enthalpy drop into shaft work (turbine): the isentropic efficiencies of Eqs. (5)-(7)
and (10) fall below the map's.  Channels ``P.FX_ETA_C`` and ``P.FX_ETA_T``, multipliers on
the map efficiency (1 = the map).  Both together, as the calibration's single sensitivity
test does (paper, "Results and Discussion"); the single-machine forms with the flow
capacity are ``compressor_deterioration`` and ``turbine_deterioration``.

Not a diagnosis candidate (``diagnosis_candidate = False``): each of its halves is the
efficiency half of a deterioration effect, which a plain ``diagnose`` fits anyway, and both
machines worn at once is a two-effect answer of those.  Measured (bench-diagnosis seed 1,
case 38, a true turbine efficiency 0.91 alone): as a candidate it was chosen with the
compressor efficiency at 1.0135, 5.6 standard errors (0.0024, from the fit's Jacobian) off
neutral, taking up the calibrated twin's compressor-map error for 3 % of J -- so no
tolerance from the fit's own uncertainty could have reduced it to the turbine half, and
the overlapping entry turned a found turbine deterioration into a wrong confident answer.
"""
from __future__ import annotations

import numpy as np

from ..model.layout import P
from .base import Effect, EffectParam, register


@register
class EfficiencyScale(Effect):
    """Multiply the compressor and/or turbine isentropic efficiency (fouling, tip clearance)."""

    name = "efficiency_scale"
    parameters = (
        EffectParam("compressor", 1.0, "-", bounds=(0.5, 1.1), neutral=1.0, search=(0.85, 1.03), moderate=0.96,
                    why="fouling, erosion and tip clearance cost a worn compressor up to ~10-15 % of its efficiency; a map "
                        "more than ~3 % pessimistic would have been caught at calibration"),
        EffectParam("turbine", 1.0, "-", bounds=(0.5, 1.1), neutral=1.0, search=(0.85, 1.03), moderate=0.97,
                    why="same for the turbine (tip clearance, deposits on the nozzle and blades)"),
    )
    acts_on = "P.FX_ETA_C, P.FX_ETA_T (Eqs. 5-7, 10)"
    physics = "isentropic efficiencies of compressor and turbine below their maps"
    signature = {"compressor_outlet_temperature": +1, "electrical_power": -1}
    diagnosis_candidate = False
    why_not_candidate = ("its compressor and turbine halves are the efficiency halves of compressor_deterioration "
                         "and turbine_deterioration; both at once is a two-effect answer of those")

    def apply(self, p: np.ndarray) -> None:
        p[:, P.FX_ETA_C] *= self.params["compressor"]
        p[:, P.FX_ETA_T] *= self.params["turbine"]
