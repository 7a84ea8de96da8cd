"""Driving the twin with a bench bag: its input table and its initial state.

Shared by ``compare`` (validation), ``diagnose`` and ``calibrate`` (studies); it lives in
``io`` so the core's calibration can use it without importing the analysis layer.  The
model of the bench this encodes is described in :mod:`mgt_twin.validation.compare`.
"""
from __future__ import annotations

import numpy as np

from ..model.config import EngineConfig
from ..model.layout import NU, U, Y
from ..model.plant import RPM, Plant
from ..model.scenario import Scenario, initialise
from .bag import BenchRecord

SMOOTH_S = {"fuel_mass_flow": 1.0, "compressor_inlet_temperature": 5.0, "compressor_inlet_pressure": 5.0}
TOT_NOISE_HP_S = 5.0      # closed loop: TOT reading noise = reading - its 5 s centred mean
INIT_FIT_S = 3.0          # t = 0 values: intercept of a line fitted to the first 3 s
STEADY_CHECK_S = 10.0     # a bag whose recuperator hot outlet drifts less than STEADY_DRIFT_K
STEADY_DRIFT_K = 1.0      # over its first 10 s starts at a steady state


def _fill(x: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Linear interpolation over masked samples (held at the ends)."""
    i = np.arange(len(x))
    if ok.all():
        return x.copy()
    return np.interp(i, i[ok], x[ok])


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples, window shrinking at the record ends."""
    if n <= 1:
        return x.copy()
    k = np.ones(n)
    num = np.convolve(x, k, mode="same")
    den = np.convolve(np.ones_like(x), k, mode="same")
    return num / den


def twin_inputs(rec: BenchRecord, cfg: EngineConfig, smooth_s: dict | None = None,
                closed_loop: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Input table (n, NU) for the twin from the bag, and a mask of samples with valid inputs.

    ``closed_loop``: the twin's fuel controller closes on the bag's ``cmd/tot_ref`` wherever
    the bag's ``cmd/fuel_closed_loop`` is true (elsewhere the measured fuel drives it);
    default: measured fuel everywhere (open loop, as the paper validates).
    """
    sm = dict(SMOOTH_S, **(smooth_s or {}))
    fs = cfg["sensors.sample_rate_hz"]
    u = np.zeros((rec.n, NU))
    ok_all = np.ones(rec.n, bool)
    mode = (rec.commands["fuel_closed_loop"] > 0.5) if closed_loop else np.zeros(rec.n, bool)
    for name, col in (("fuel_mass_flow", U.M_F_OPEN), ("compressor_inlet_temperature", U.T_IN),
                      ("compressor_inlet_pressure", U.P_IN)):
        ok = rec.mask[name]
        ok_all &= (ok | mode) if name == "fuel_mass_flow" else ok
        if not ok.any():          # (closed loop: a bag without any fuel reading still runs)
            u[:, col] = 0.0
            continue
        u[:, col] = _smooth(_fill(rec.signals[name], ok), int(round(sm[name] * fs)))
    u[:, U.N_REF_RPM] = rec.commands["n_ref_rpm"]
    u[:, U.TOT_REF] = rec.commands["tot_ref_k"]
    u[:, U.FUEL_MODE] = mode.astype(float)
    u[:, U.P_AMB] = cfg["ambient.p_pa"]
    if closed_loop and mode.any():
        # the bench's controller acted on the bench's noisy TOT reading: give the twin's
        # controller the same noise (the reading minus its 5 s centred mean), else the
        # bench's fuel jitter (its PI answering thermocouple noise) counts as model error
        name = "turbine_outlet_temperature"
        x = _fill(rec.signals[name], rec.mask[name])
        u[:, U.TOT_NOISE] = np.where(mode, x - _smooth(x, int(round(TOT_NOISE_HP_S * fs))), 0.0)
    return u, ok_all


def _head_mean(rec: BenchRecord, name: str, seconds: float = INIT_FIT_S) -> float:
    """Value of a measured signal at t = 0: intercept of a line fitted to its first ``seconds``."""
    dt = float(rec.time[1] - rec.time[0]) if rec.n > 1 else 1.0
    n = max(2, int(round(seconds / dt)))
    x, t = rec.signals[name][:n], rec.time[:n]
    ok = np.isfinite(x)
    if ok.sum() < 3:                           # masked start: first valid samples, averaged
        x = rec.signals[name][np.isfinite(rec.signals[name])][:n]
        return float(np.mean(x)) if len(x) else float("nan")
    slope, icpt = np.polyfit(t[ok], x[ok], 1)
    return float(icpt)


def wall_thermocouples(rec: BenchRecord) -> tuple[list[int], float | None]:
    """Kernel output columns of the recuperator outlet thermocouples the bag logs, and the
    mean of their t = 0 values (None when it logs neither): what a hot start's wall
    temperature is matched to."""
    present = [n for n in WALL_COLUMNS if rec.mask[n].any()]
    if not present:
        return [], None
    return [WALL_COLUMNS[n] for n in present], float(np.mean([_head_mean(rec, n) for n in present]))


def outlet_mean(pl: Plant, u0: np.ndarray, cols: list[int]) -> np.ndarray:
    """Per engine, the mean of the output columns ``cols`` at the first sample from ``pl``'s
    state; ``pl`` itself is not advanced."""
    probe = Plant.__new__(Plant)
    probe.__dict__.update(pl.__dict__)
    probe.x = pl.x.copy()
    return probe.simulate(u0[None, :]).y[:, 0][:, cols].mean(axis=1)


def initial_plant(rec: BenchRecord, cfg: EngineConfig, u: np.ndarray, effects=()) -> tuple[Plant, dict]:
    """A twin put at the bag's first samples (see the module docstring); returns (plant, info)."""
    cols, wall_target = wall_thermocouples(rec)
    speed_rpm = (_head_mean(rec, "shaft_speed") / RPM if rec.mask["shaft_speed"].any()
                 else float(rec.commands["n_ref_rpm"][0]))
    m_f = _head_mean(rec, "fuel_mass_flow")
    if wall_target is not None:
        target = wall_target
    elif rec.mask["turbine_outlet_temperature"].any():
        target = _head_mean(rec, "turbine_outlet_temperature") - WALL_BELOW_TOT_K
    else:
        target = cfg["fuel_controller.tot_ref_design_k"] - WALL_BELOW_TOT_K
    u0 = u[0].copy()
    u0[U.M_F_OPEN] = m_f

    def settled(t_wall: float) -> tuple[Plant, float]:
        sc = Scenario("bag", "initial state from the bag", float(rec.time[-1]), False,
                      {"kind": "hot", "speed_frac": speed_rpm / cfg["design.speed_rpm"],
                       "fuel_frac": m_f / cfg["fuel_controller.fuel_nominal_kg_s"],
                       "recuperator_wall_k": float(t_wall)}, {}, rec.source)
        pl = Plant(cfg, n=1, effects=list(effects))
        initialise(pl, sc, u0)
        return pl, float(outlet_mean(pl, u0, cols)[0]) if cols else target

    n10 = min(rec.n, int(round(STEADY_CHECK_S / (rec.time[1] - rec.time[0]))))
    drift = next((n for n in ("recuperator_hot_outlet_temperature", "turbine_outlet_temperature",
                              "recuperator_cold_outlet_temperature") if rec.mask[n].any()), None)
    t6 = rec.signals[drift][:n10] if drift else np.zeros(0)
    t6 = t6[np.isfinite(t6)]
    if len(t6) > 10 and abs(np.mean(t6[-len(t6) // 4:]) - np.mean(t6[:len(t6) // 4])) < STEADY_DRIFT_K:
        # the bag starts at a steady state: solve it at the speed and TOT averaged over the
        # steady check window (a 10 s mean: a quarter of the variance of a 3 s intercept)
        from ..model.steady import steady_state

        def steady_mean(name: str) -> float:
            x = rec.signals[name][:n10]
            return float(np.mean(x[np.isfinite(x)]))
        speed_rpm = steady_mean("shaft_speed") / RPM if rec.mask["shaft_speed"].any() else speed_rpm
        if rec.mask["turbine_outlet_temperature"].any():
            tot = steady_mean("turbine_outlet_temperature")
            pt = steady_state(cfg, speed_rpm=speed_rpm, tot_ref_k=tot, t_in=u0[U.T_IN], p_in=u0[U.P_IN],
                              effects=list(effects))
        else:        # no TOT thermocouple: the steady state of the measured fuel flow
            tot = None
            pt = steady_state(cfg, speed_rpm=speed_rpm, m_f=steady_mean("fuel_mass_flow"), t_in=u0[U.T_IN],
                              p_in=u0[U.P_IN], effects=list(effects))
        pl = Plant(cfg, n=1, effects=list(effects))
        pl.x[:] = pt.plant.x[0]
        return pl, {"kind": "steady", "speed_rpm": speed_rpm, "tot_k": tot}
    tw0 = target
    pl, f0 = settled(tw0)
    info = {"kind": "hot", "speed_rpm": speed_rpm, "fuel_kg_s": m_f, "recuperator_wall_first_guess_k": tw0}
    tw1 = tw0 + (target - f0)
    for _ in range(2):
        if abs(target - f0) < WALL_TOL_K:
            break
        pl1, f1 = settled(tw1)
        slope = (f1 - f0) / (tw1 - tw0) if tw1 != tw0 else 1.0
        tw0, f0, pl = tw1, f1, pl1
        tw1 = tw0 + (target - f0) / (slope if abs(slope) > 1e-3 else 1.0)
    info["recuperator_wall_k"] = tw0
    info["recuperator_mean_mismatch_k"] = target - f0
    return pl, info


WALL_COLUMNS = {"recuperator_cold_outlet_temperature": Y.T3, "recuperator_hot_outlet_temperature": Y.T6}
WALL_SIGNALS = tuple(WALL_COLUMNS)
WALL_TOL_K = 0.05         # K: a start whose recuperator outlets are this close to the bag's needs no secant step
WALL_BELOW_TOT_K = 30.0   # no recuperator thermocouple: wall start guess this far below the TOT (then the secant)
