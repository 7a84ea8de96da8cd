"""Calibration of the engine config to the manufacturer's nominal point (Table 1).

Targets at ISO ambient, 100 krpm: P_el = 10 kWe and eta_el = 25 % (so the fuel flow is
P_el / (eta_el LHV), fixed), exhaust flow 160 g/s, recuperator effectiveness 0.90, and
the compressor running at its map design point (beta_d, corrected speed 1.0).

Unknowns, each a number the paper itself says is "calibrated" or "from experiments":
compressor design flow (air flow), turbine design flow (swallowing capacity, which
places the operating point on the compressor map), bearing loss at the nominal point
(Eq. 20, "determined from the experimental results at the nominal point"), recuperator
UA (Eqs. 12-13, "calibrated to match the effectiveness"), and finally the TOT reference
and nominal fuel flow that result.  Solved with scipy's least_squares on the steady
model; ``write`` puts the numbers back into the YAML, marked ``source: calibrated``.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, least_squares

from ..errors import ConfigError
from ..model.config import EngineConfig, load_config
from ..model.layout import Y
from ..model.plant import gas_model
from ..model.steady import steady_state


def _design_beta(cfg: EngineConfig) -> float:
    from ..components.maps import load_map
    return load_map(cfg.file("compressor.map_file")).design_beta


def calibrate(cfg: EngineConfig | None = None, verbose: bool = False) -> dict[str, float]:
    """Return the calibrated values (config keys -> numbers)."""
    cfg = cfg if cfg is not None else load_config()
    lhv = gas_model(cfg).lhv()
    m_f = cfg["design.p_el_w"] / (cfg["design.eta_el"] * lhv)
    m_air = cfg["design.exhaust_flow_kg_s"] - m_f
    beta_d = _design_beta(cfg)
    x0 = np.array([cfg["turbine.flow_design_kg_s"], cfg["shaft.bearing_loss_nominal_w"] / 1e3,
                   cfg["recuperator.ua_w_k"] / 1e3])

    def trial(x: np.ndarray) -> EngineConfig:
        return cfg.replace(compressor__flow_design_kg_s=m_air, turbine__flow_design_kg_s=float(x[0]),
                           shaft__bearing_loss_nominal_w=float(x[1] * 1e3), recuperator__ua_w_k=float(x[2] * 1e3),
                           recuperator__model="paper")

    def residual(x: np.ndarray) -> np.ndarray:
        y = steady_state(trial(x), m_f=m_f).y
        r = np.array([(y[Y.BETA_C] - beta_d) * 10.0, (y[Y.P_EL] - cfg["design.p_el_w"]) / 1e3,
                      (y[Y.EPS_REC] - cfg["design.recuperator_effectiveness"]) * 100.0])
        if verbose:
            print("calibrate:", x, r)
        return r

    sol = least_squares(residual, x0, x_scale=np.abs(x0), xtol=1e-10, ftol=1e-10)
    cal = trial(sol.x)
    point = steady_state(cal, m_f=m_f).y
    ua_b = brentq(lambda ua: steady_state(cal.replace(recuperator__model="bounded",
                                                      recuperator__ua_bounded_w_k=ua), m_f=m_f).y[Y.EPS_REC]
                  - cfg["design.recuperator_effectiveness"], 1000.0, 20000.0, xtol=0.1)
    return {
        "compressor.flow_design_kg_s": m_air,
        "turbine.flow_design_kg_s": float(sol.x[0]),
        "shaft.bearing_loss_nominal_w": float(sol.x[1] * 1e3),
        "recuperator.ua_w_k": float(sol.x[2] * 1e3),
        "recuperator.ua_bounded_w_k": float(ua_b),
        "fuel_controller.tot_ref_design_k": float(point[Y.T5]),
        "fuel_controller.fuel_nominal_kg_s": float(m_f),
    }


def write(path: Path, values: dict[str, float]) -> None:
    """Rewrite the ``value:`` of each calibrated key, keeping comments and notes (written
    through :func:`mgt_twin.atomic.write_text`: replaced whole, a link to the config kept)."""
    from ..atomic import write_text
    text = Path(path).read_text()
    for key, v in values.items():
        section, name = key.split(".")
        pat = re.compile(rf"(^{section}:\n(?:(?:  .*|\s*)\n)*?  {name}:\s*\{{value:\s*)([^,]+)(,)", re.M)
        text, n = pat.subn(lambda m, v=v: f"{m.group(1)}{v:.6g}{m.group(3)}", text, count=1)
        if n != 1:
            raise ConfigError(path, key, "an entry `{value: ...}` to write the calibrated value into")
    write_text(path, text, option="--write")
