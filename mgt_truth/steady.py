"""Steady operating points of the truth engine and their headline figures."""
from __future__ import annotations

from . import solver
from .faults import parse_faults, plant_mods
from .simulate import model_for


def steady(*, engine: int = 1, speed_frac: float = 1.0, tot_ref_k: float | None = None, ambient_c: float = 15.0,
           ambient_pa: float = 101325.0, faults=()) -> solver.SteadyPoint:
    """The steady state of engine 1 or 2 at ``speed_frac`` x design speed in the TOT loop at
    ``tot_ref_k`` (default: the engine's design TOT); ``.figures`` holds P_el (W), efficiency,
    exhaust flow (kg/s), TOT / TIT (K), pressure ratio p2/p1, recuperator effectiveness and more."""
    model = model_for(engine)
    return solver.steady_state(model, speed_frac=speed_frac, tot_ref_k=tot_ref_k, t_amb_k=ambient_c + 273.15,
                               p_amb_pa=ambient_pa, mods=plant_mods(parse_faults(faults), 0.0))
