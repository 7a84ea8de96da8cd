"""Sensitivity of the electrical efficiency to the isentropic efficiencies (paper, Results).

The paper lowers eta_c,is and then eta_t,is by 1, 5 and 10 % (relative), re-solves the
nominal point and reports the loss of eta_el in percentage points.  Here the same is
done at 100 krpm and the design TOT reference with the steady solver.
"""
from __future__ import annotations

from ..model.config import EngineConfig, load_config
from ..model.steady import steady_state

PAPER_POINTS = {"compressor": {"1": 0.36, "5": 1.92, "10": 4.15},
                "turbine": {"1": 0.58, "5": 3.01, "10": 6.24}}
_KEYS = {"compressor": "compressor__eta_design", "turbine": "turbine__eta_design"}
_CFG_KEYS = {"compressor": "compressor.eta_design", "turbine": "turbine.eta_design"}


def sensitivity(cfg: EngineConfig | None = None, steps=(1, 5, 10)) -> dict[str, dict[str, float]]:
    """Percentage points of eta_el lost per relative drop of each isentropic efficiency."""
    cfg = cfg if cfg is not None else load_config()
    base = steady_state(cfg).summary()["eta_el"]
    out: dict[str, dict[str, float]] = {}
    for comp, key in _KEYS.items():
        out[comp] = {}
        for pct in steps:
            trial = cfg.replace(**{key: cfg[_CFG_KEYS[comp]] * (1.0 - pct / 100.0)})
            eta = steady_state(trial).summary()["eta_el"]
            out[comp][str(pct)] = round(100.0 * (base - eta), 4)
    return out
