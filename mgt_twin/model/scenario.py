"""Scenarios as data: ``config/scenarios/<name>.yaml`` -> inputs table and initial state.

A scenario names its duration, the fuel mode (open loop with a fuel schedule, as the
paper's Fig. 8 validation; or closed loop on TOT_ref, as Fig. 12), how the engine starts
(``hot``: fast states settled with the recuperator wall held at a given temperature;
``steady``: a full steady state) and piecewise-linear profiles of N_ref, fuel, TOT_ref and
the inlet boundary conditions.  Nothing about a scenario is a code path.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..paths import share_dir
from .config import EngineConfig, read_yaml, real, refuse_unknown
from .layout import P, U, X
from .plant import Plant, inputs

PROFILE_KEYS = ("n_ref_frac", "fuel_frac", "tot_ref_frac", "t_in_k", "p_in_pa")
INITIAL_KINDS = ("hot", "steady")
TOP_KEYS = ("name", "description", "duration_s", "fuel_mode", "initial", "profiles")
INITIAL_KEYS = {"hot": ("kind", "speed_frac", "fuel_frac", "recuperator_wall_k"), "steady": ("kind", "speed_frac")}
HOT_SETTLE_S = 120.0          # simulated seconds to settle the fast states of a hot start
HOT_SETTLE_SCALE = 0.05       # heat-capacity scale while settling (wall held)


def scenario_dir() -> Path:
    return share_dir() / "config" / "scenarios"


def available() -> list[str]:
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


@dataclass
class Scenario:
    name: str
    description: str
    duration_s: float
    closed_loop: bool
    initial: dict
    profiles: dict[str, np.ndarray]
    source: str

    def profile(self, key: str, t: np.ndarray, default: float) -> np.ndarray:
        """Piecewise-linear profile at times ``t`` (steps allowed: repeated times)."""
        pts = self.profiles.get(key)
        if pts is None:
            return np.full(t.shape, default)
        return np.interp(t, pts[:, 0], pts[:, 1])


def _profile(src: str, key: str, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):      # OverflowError: an integer no float can hold
        raise ConfigError(src, f"profiles.{key}", "a list of [time_s, value] pairs") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 1 or not np.all(np.isfinite(arr)):
        raise ConfigError(src, f"profiles.{key}", "a list of [time_s, value] pairs of finite numbers")
    if np.any(np.diff(arr[:, 0]) < 0):
        raise ConfigError(src, f"profiles.{key}", "non-decreasing times")
    if key in ("t_in_k", "p_in_pa"):
        if np.any(arr[:, 1] <= 0):
            raise ConfigError(src, f"profiles.{key}", "values > 0 (an absolute temperature or pressure)")
    elif np.any(arr[:, 1] < 0):
        raise ConfigError(src, f"profiles.{key}", "values >= 0")
    return arr


def load_scenario(name_or_path: str) -> Scenario:
    """Load a shipped scenario by name, or a YAML file by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = scenario_dir() / f"{name_or_path}.yaml"
        if not path.is_file():
            raise ConfigError("--scenario", name_or_path, "one of " + ", ".join(available()))
    if not path.is_file():
        raise ConfigError(path, "(file)", "an existing scenario YAML file")
    src = str(path)
    doc = read_yaml(path)
    if not isinstance(doc, dict):
        raise ConfigError(src, "(top level)", "a mapping")
    refuse_unknown(src, "", doc, TOP_KEYS)
    for key in ("name", "duration_s", "fuel_mode", "initial", "profiles"):
        if key not in doc:
            raise ConfigError(src, key, "a value here (missing)")
    dur = doc["duration_s"]
    if real(dur) is None or not real(dur) > 0:
        raise ConfigError(src, "duration_s", "a finite number > 0", dur)
    if doc["fuel_mode"] not in ("open_loop", "closed_loop"):
        raise ConfigError(src, "fuel_mode", "open_loop or closed_loop", doc["fuel_mode"])
    init = doc["initial"]
    if not isinstance(init, dict) or init.get("kind") not in INITIAL_KINDS:
        raise ConfigError(src, "initial.kind", "one of " + "|".join(INITIAL_KINDS))
    refuse_unknown(src, "initial.", init, INITIAL_KEYS[init["kind"]])
    sf = init.get("speed_frac")
    if real(sf) is None or not 0.2 <= real(sf) <= 1.1:
        raise ConfigError(src, "initial.speed_frac", "a number in [0.2, 1.1]", sf)
    if init["kind"] == "hot":
        for k in ("fuel_frac", "recuperator_wall_k"):
            v = init.get(k)
            if real(v) is None or not real(v) > 0:
                raise ConfigError(src, f"initial.{k}", "a finite number > 0", v)
    prof = doc["profiles"]
    if not isinstance(prof, dict):
        raise ConfigError(src, "profiles", "a mapping of profiles")
    refuse_unknown(src, "profiles.", prof, PROFILE_KEYS)
    if "n_ref_frac" not in prof:
        raise ConfigError(src, "profiles.n_ref_frac", "a profile here (missing)")
    closed = doc["fuel_mode"] == "closed_loop"
    if not closed and "fuel_frac" not in prof:
        raise ConfigError(src, "profiles.fuel_frac", "a fuel profile for open_loop (missing)")
    return Scenario(str(doc["name"]), str(doc.get("description", "")), float(dur), closed, init,
                    {k: _profile(src, k, v) for k, v in prof.items()}, src)


def build_inputs(sc: Scenario, cfg: EngineConfig) -> np.ndarray:
    """Input table (n_samples, NU) at the bench's sample rate."""
    ts = 1.0 / cfg["sensors.sample_rate_hz"]
    n = int(round(sc.duration_s / ts)) + 1
    t = np.arange(n) * ts
    return inputs(
        n,
        n_ref_rpm=sc.profile("n_ref_frac", t, 1.0) * cfg["design.speed_rpm"],
        tot_ref=sc.profile("tot_ref_frac", t, 1.0) * cfg["fuel_controller.tot_ref_design_k"],
        fuel_mode=1 if sc.closed_loop else 0,
        m_f_open=sc.profile("fuel_frac", t, 1.0) * cfg["fuel_controller.fuel_nominal_kg_s"],
        t_in=sc.profile("t_in_k", t, cfg["ambient.t_k"]),
        p_in=sc.profile("p_in_pa", t, cfg["ambient.p_pa"]),
        p_amb=cfg["ambient.p_pa"],
    )


def initialise(plant: Plant, sc: Scenario, u0: np.ndarray, wall_k: np.ndarray | None = None) -> None:
    """Put every engine of ``plant`` at the scenario's initial state (consistent with u0).

    ``wall_k`` (hot start only): a recuperator wall temperature per engine instead of the
    scenario's one -- for an ensemble whose engines carry different effects, each matched
    to the same measured recuperator outlets (:mod:`mgt_twin.diagnosis.ensemble`)."""
    from .steady import steady_state
    cfg = plant.cfg
    speed = sc.initial["speed_frac"] * cfg["design.speed_rpm"]
    if sc.initial["kind"] == "steady":
        pt = steady_state(cfg, speed_rpm=speed, tot_ref_k=u0[U.TOT_REF], t_in=u0[U.T_IN], p_in=u0[U.P_IN],
                          effects=plant.effects)
        plant.x[:] = pt.plant.x[0]
        return
    m_f = sc.initial["fuel_frac"] * cfg["fuel_controller.fuel_nominal_kg_s"]
    t_w = sc.initial["recuperator_wall_k"]
    if wall_k is None:
        plant.set_state(speed, m_f, 0.0, t_wall=t_w, tot=t_w + 50.0, tit=t_w + 150.0,
                        t_c_out=u0[U.T_IN] * 1.1)
    else:
        for k, tw in enumerate(np.broadcast_to(np.asarray(wall_k, dtype=float), (plant.n,))):
            plant.set_state(speed, m_f, 0.0, t_wall=float(tw), tot=float(tw) + 50.0, tit=float(tw) + 150.0,
                            t_c_out=u0[U.T_IN] * 1.1, engine=k)
    saved = plant.p[:, [P.WALL_FROZEN, P.THERMAL_SCALE]].copy()
    plant.p[:, P.WALL_FROZEN] = 1.0
    plant.p[:, P.THERMAL_SCALE] = HOT_SETTLE_SCALE
    n = int(round(HOT_SETTLE_S / plant.p[0, P.SAMPLE_DT]))
    u = np.repeat(u0[None, :], n, axis=0)
    u[:, U.FUEL_MODE] = 0
    u[:, U.M_F_OPEN] = m_f
    plant.simulate(u)
    plant.p[:, [P.WALL_FROZEN, P.THERMAL_SCALE]] = saved
    plant.x[:, X.TOT_MEAS] = plant.x[:, X.T_T_OUT]      # the thermocouple starts at the true TOT
    plant.restart_memories()                             # shaper and power meter start with the run
